//! With the `ros1` feature: Rust types for the vendored ROS 1 messages (`ros1_msgs/`), with
//! the MD5 sums and definitions ROS checks, generated into OUT_DIR. Without it: nothing.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "ros1")]
    ros1::generate();
}

#[cfg(feature = "ros1")]
mod ros1 {
    use std::path::PathBuf;

    pub fn generate() {
        let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"))
            .join("ros1_msgs");
        println!("cargo:rerun-if-changed={}", root.display());
        let (source, inputs) =
            roslibrust_codegen::find_and_generate_ros_messages_without_ros_package_path(vec![
                root.clone()
            ])
            .unwrap_or_else(|e| panic!("generating ROS messages from {}: {e}", root.display()));
        for p in &inputs {
            println!("cargo:rerun-if-changed={}", p.display());
        }
        let out =
            PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("ros1_msgs.rs");
        std::fs::write(&out, source.to_string())
            .unwrap_or_else(|e| panic!("writing {}: {e}", out.display()));
    }
}
