//! `cylrun self-collision`: derive and write a robot's self-collision matrix.

use std::path::Path;

use super::{Exit, Failure};
use crate::collision::derive_matrix;
use crate::robot::load_chain;

/// Samples the matrix and writes it to `out` (or stdout).
pub fn run(
    urdf: &Path,
    base: &str,
    tip: &str,
    samples: u32,
    seed: u64,
    out: Option<&Path>,
) -> Result<Exit, Failure> {
    let chain = load_chain(urdf, base, tip).map_err(|e| Failure::Input(e.to_string()))?;
    let text = derive_matrix(&chain, samples, seed).to_yaml();
    match out {
        Some(path) => {
            std::fs::write(path, text).map_err(|e| Failure::write(path, e))?;
            println!("wrote {}", path.display());
        }
        None => print!("{text}"),
    }
    Ok(Exit::Success)
}
