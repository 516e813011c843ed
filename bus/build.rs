//! Generates the liblcm bindings when the `lcm` feature is on; does nothing otherwise.
//!
//! liblcm is found with pkg-config (`lcm.pc`, which needs glib's headers) and the bindings
//! are generated with bindgen (which needs libclang) into `$OUT_DIR/lcm_bindings.rs`. If
//! either is missing the build stops with one message naming the Debian packages to install.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_LCM").is_some() {
        #[cfg(feature = "lcm")]
        lcm::generate();
    }
}

#[cfg(feature = "lcm")]
mod lcm {
    use std::path::PathBuf;

    const INSTALL: &str = "apt-get install liblcm-dev libglib2.0-dev libclang-dev clang";

    /// Stops the build with one message: what failed and what to install.
    fn fail(what: &str, detail: &str) -> ! {
        let detail = detail.trim();
        eprintln!(
            "error: the `lcm` feature of selfother-bus needs {what}, which was not found \
             ({detail}).\nInstall it with: {INSTALL}\n(or build without `--features lcm`)."
        );
        std::process::exit(1);
    }

    pub fn generate() {
        println!("cargo:rerun-if-changed=src/lcm/wrapper.h");
        let lib = match pkg_config::Config::new().probe("lcm") {
            Ok(lib) => lib,
            Err(e) => fail(
                "liblcm (pkg-config package `lcm`, with glib's headers)",
                &e.to_string(),
            ),
        };

        let mut builder = bindgen::Builder::default()
            .header("src/lcm/wrapper.h")
            .clang_args(
                lib.include_paths
                    .iter()
                    .map(|p| format!("-I{}", p.display())),
            )
            .allowlist_function("lcm_create")
            .allowlist_function("lcm_destroy")
            .allowlist_function("lcm_publish")
            .allowlist_function("lcm_subscribe")
            .allowlist_function("lcm_unsubscribe")
            .allowlist_function("lcm_handle_timeout")
            .allowlist_function("lcm_get_fileno")
            .allowlist_function("lcm_subscription_set_queue_capacity")
            .allowlist_type("lcm_recv_buf_t")
            .allowlist_type("lcm_subscription_t")
            .allowlist_var("LCM_MAX_CHANNEL_NAME_LENGTH")
            .allowlist_var("LCM_MAX_MESSAGE_SIZE")
            .generate_comments(false)
            .formatter(bindgen::Formatter::None)
            .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
        // Generate code for the workspace's rust-version, not only for the newest compiler.
        if let Ok(target) = bindgen::RustTarget::stable(80, 0) {
            builder = builder.rust_target(target);
        }

        // bindgen panics when it cannot load libclang: turn that into the same one message.
        let previous_hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let generated =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || builder.generate()));
        std::panic::set_hook(previous_hook);
        let bindings = match generated {
            Ok(Ok(bindings)) => bindings,
            Ok(Err(e)) => fail("libclang and the C headers of liblcm", &e.to_string()),
            Err(panic) => {
                let detail = panic
                    .downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| panic.downcast_ref::<&str>().copied())
                    .unwrap_or("bindgen could not run");
                fail("libclang (for bindgen)", detail)
            }
        };

        let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
        if let Err(e) = bindings.write_to_file(out.join("lcm_bindings.rs")) {
            eprintln!(
                "error: cannot write the liblcm bindings to {}: {e}",
                out.display()
            );
            std::process::exit(1);
        }
    }
}
