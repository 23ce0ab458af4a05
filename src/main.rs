//! The `cylrun` binary: parse the command line, run, exit with the documented code.

fn main() -> std::process::ExitCode {
    // Log lines go to stderr: cylrun's warnings and Zenoh's errors, more with `RUST_LOG`
    // (e.g. `RUST_LOG=zenoh_link_tls=debug` for a TLS handshake).
    zenoh::init_log_from_env_or("error,cylrun=warn");
    std::process::ExitCode::from(cylrun::cli::main() as u8)
}
