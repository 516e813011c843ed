//! A Zenoh router in our own process: a session opened in router mode (zenohd is that plus
//! plugins). Clients that can reach only the router reach each other through it.

use std::path::Path;

use super::{close_session, open_session, ZenohUrl};
use crate::BusError;

/// A running router; dropping it closes it.
pub struct Router {
    session: Option<zenoh::Session>,
    url: ZenohUrl,
}

impl Router {
    /// Starts a router listening on `listen` (Zenoh endpoints such as `tcp/0.0.0.0:7447`),
    /// with the rest of its configuration (TLS, access control, more endpoints) from the Zenoh
    /// JSON5 file `config`. Its configuration is made as a bus URL's ([`ZenohUrl::config`]):
    /// multicast scouting is off, whatever the file says.
    pub fn start(listen: &[String], config: Option<&Path>) -> Result<Self, BusError> {
        let what = format!("router listening on {}", listen.join(", "));
        let url = ZenohUrl::router(listen, config);
        let session = open_session(&what, url.config(&what)?)?;
        Ok(Self {
            session: Some(session),
            url,
        })
    }

    /// The endpoints given to [`Router::start`] (the config file may add more).
    pub fn listen(&self) -> &[String] {
        &self.url.listen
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
