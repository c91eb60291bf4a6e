//! `quadmesh`: the command-line tool (see the library, `quadmesh_cli`, for the commands).

fn main() -> std::process::ExitCode {
    quadmesh_cli::run(std::env::args_os())
}
