//! `stewart-custom`: the stock `stewart` command line with the `pd_gravity` controller of
//! this crate registered, so `stewart-custom simulate | experiment | tune | deploy` accept
//! `type = "pd_gravity"` (see `pd_gravity.toml`).

fn main() -> std::process::ExitCode {
    // Using the crate links it, and with it its typetag registration.
    custom_controller::link();
    stewart::cli::main()
}
