//! `tractor-node`: runs a tractor unit of the train (see `node`).

fn main() -> std::process::ExitCode {
    node::cli::main(node::Role::Tractor)
}
