//! Meeting the ROS master and noticing when it goes: [`connect`] registers the node, retrying
//! with backoff while the master is down (saying so, clearly, once per attempt); [`Watchdog`]
//! asks the master every second whether it still knows the node — a master that restarted has
//! forgotten every node, and the session must register again. A master that is merely down
//! is no reason to stop: TCPROS links between nodes keep working without it.

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;
use std::time::Duration;

use roslibrust::ros1::{MasterClient, NodeHandle};

use super::names::RosNames;

/// What the master said last time it was asked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MasterState {
    /// It knows this node at this node's URI.
    Registered = 0,
    /// It does not answer (down, or the network is).
    Unreachable = 1,
    /// It answers but does not know this node: it restarted.
    Forgotten = 2,
}

/// Registers `names.node` with the master; on failure waits (0.5 s doubling up to 8 s) and
/// tries again until `give_up` says stop (then `None`). `on_retry` hears each failure and
/// the wait that follows.
pub async fn connect(
    names: &RosNames,
    mut give_up: impl FnMut() -> bool,
    mut on_retry: impl FnMut(&str, Duration),
) -> Option<NodeHandle> {
    let mut wait = Duration::from_millis(500);
    loop {
        if give_up() {
            return None;
        }
        let attempt = tokio::time::timeout(
            Duration::from_secs(5),
            NodeHandle::new(&names.master_uri, &names.node),
        )
        .await;
        let why = match attempt {
            Ok(Ok(nh)) => return Some(nh),
            Ok(Err(e)) => e.to_string(),
            Err(_) => "no answer within 5 s".to_owned(),
        };
        on_retry(&why, wait);
        let until = tokio::time::Instant::now() + wait;
        while tokio::time::Instant::now() < until {
            if give_up() {
                return None;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        wait = (wait * 2).min(Duration::from_secs(8));
    }
}

/// Asks the master about this node once a second, in its own task; [`Watchdog::state`] is
/// the last answer. Dropping it stops the task.
pub struct Watchdog {
    state: Arc<AtomicU8>,
    task: tokio::task::JoinHandle<()>,
}

impl Watchdog {
    /// Starts watching `nh`'s registration.
    pub async fn start(nh: &NodeHandle, names: &RosNames) -> Self {
        let state = Arc::new(AtomicU8::new(MasterState::Registered as u8));
        let uri = nh.get_client_uri().await.unwrap_or_default();
        let (master, node) = (names.master_uri.clone(), names.node.clone());
        let shared = Arc::clone(&state);
        let task = tokio::spawn(async move {
            let mut tick = tokio::time::interval(Duration::from_secs(1));
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                tick.tick().await;
                let answer = async {
                    let client = MasterClient::new(&master, &uri, &node).await.ok()?;
                    Some(client.lookup_node(&node).await)
                };
                let now = match tokio::time::timeout(Duration::from_secs(2), answer).await {
                    Ok(Some(Ok(at))) if at == uri => MasterState::Registered,
                    Ok(Some(Ok(_))) => MasterState::Forgotten,
                    // The master answered with an error: it does not know the node.
                    Ok(Some(Err(roslibrust::ros1::RosMasterError::MasterError(_)))) => {
                        MasterState::Forgotten
                    }
                    _ => MasterState::Unreachable,
                };
                shared.store(now as u8, Ordering::Relaxed);
            }
        });
        Self { state, task }
    }

    /// The master's last answer.
    pub fn state(&self) -> MasterState {
        match self.state.load(Ordering::Relaxed) {
            0 => MasterState::Registered,
            1 => MasterState::Unreachable,
            _ => MasterState::Forgotten,
        }
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.task.abort();
    }
}
