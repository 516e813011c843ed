//! A Zenoh router in our own process: a session opened in router mode (zenohd is that plus
//! plugins). Clients that can reach only the router reach each other through it.

use std::path::Path;

use super::{close_session, open_session};
use crate::BusError;

/// A running router; dropping it closes it.
pub struct Router {
    session: Option<zenoh::Session>,
    listen: Vec<String>,
}

impl Router {
    /// Starts a router listening on `listen` (Zenoh endpoints such as `tcp/0.0.0.0:7447`),
    /// with the rest of its configuration (TLS, access control, more endpoints) from the Zenoh
    /// JSON5 file `config`. Multicast scouting is off unless the file turns it on.
    pub fn start(listen: &[String], config: Option<&Path>) -> Result<Self, BusError> {
        let what = format!("router listening on {}", listen.join(", "));
        let err = |reason: String| BusError::Open {
            url: what.clone(),
            reason,
        };
        let mut cfg = match config {
            Some(path) => zenoh::Config::from_file(path).map_err(|e| {
                err(format!(
                    "cannot read the Zenoh config file {}: {e}",
                    path.display()
                ))
            })?,
            None => {
                let mut cfg = zenoh::Config::default();
                cfg.insert_json5("scouting/multicast/enabled", "false")
                    .map_err(|e| err(e.to_string()))?;
                cfg
            }
        };
        cfg.insert_json5("mode", "\"router\"")
            .map_err(|e| err(e.to_string()))?;
        if !listen.is_empty() {
            let endpoints: Vec<String> = listen.iter().map(|e| format!("{e:?}")).collect();
            cfg.insert_json5("listen/endpoints", &format!("[{}]", endpoints.join(",")))
                .map_err(|e| err(format!("bad listen endpoint: {e}")))?;
        }
        let session = open_session(&what, cfg)?;
        Ok(Self {
            session: Some(session),
            listen: listen.to_vec(),
        })
    }

    /// The endpoints given to [`Router::start`] (the config file may add more).
    pub fn listen(&self) -> &[String] {
        &self.listen
    }

    /// The router's Zenoh id.
    pub fn zid(&self) -> String {
        self.session
            .as_ref()
            .map(|s| s.zid().to_string())
            .unwrap_or_default()
    }
}

impl Drop for Router {
    fn drop(&mut self) {
        if let Some(session) = self.session.take() {
            close_session(session);
        }
    }
}
