//! `seeder-node`: runs a seeder unit of the train (see `node`).

fn main() -> std::process::ExitCode {
    node::cli::main(node::Role::Seeder)
}
