//! `cylrun self-collision`: derive and write a robot's self-collision matrix.

use std::path::Path;

use super::Exit;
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
) -> Exit {
    let chain = match load_chain(urdf, base, tip) {
        Ok(chain) => chain,
        Err(e) => {
            eprintln!("cylrun: {e}");
            return Exit::InvalidInput;
        }
    };
    let text = derive_matrix(&chain, samples, seed).to_yaml();
    match out {
        Some(path) => match std::fs::write(path, text) {
            Ok(()) => {
                println!("wrote {}", path.display());
                Exit::Success
            }
            Err(e) => {
                eprintln!("cylrun: cannot write {}: {e}", path.display());
                Exit::Internal
            }
        },
        None => {
            print!("{text}");
            Exit::Success
        }
    }
}
