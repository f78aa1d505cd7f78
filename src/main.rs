//! The `stewart` binary: the stock command line of [`stewart::cli`].

fn main() -> std::process::ExitCode {
    stewart::cli::main()
}
