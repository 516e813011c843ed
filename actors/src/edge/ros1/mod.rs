//! The ROS 1 edges (cargo feature `ros1`; roslibrust's native TCPROS, no ROS install needed
//! to build): [`bridge`] to a real TIAGo, its rosbags or a fake one, and [`fake_tiago`], the
//! simulator speaking TIAGo's topics. [`names`] and [`master`] are how both meet the ROS
//! graph; [`convert`] turns ROS messages into selfother's and back; [`msgs`] are the message
//! types, generated from the vendored definitions.

pub mod bridge;
pub mod convert;
pub mod fake_tiago;
pub mod master;
pub mod msgs;
pub mod names;

/// The tokio runtime roslibrust runs on: two workers of its own, apart from the actors' actix
/// threads and the buses' delivery threads.
fn runtime() -> std::io::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("ros1")
        .enable_all()
        .build()
}
