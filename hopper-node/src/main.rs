//! `hopper-node`: runs a hopper unit of the train (see `node`).

fn main() -> std::process::ExitCode {
    node::cli::main(node::Role::Hopper)
}
