//! What the backends that take both kinds of subscriber callback in one place (LCM, Zenoh)
//! share: [`AnyHandler`], and [`subscribe_through_any!`], their [`crate::Bus::subscribe`] and
//! [`crate::Bus::subscribe_bytes`].

use crate::{BytesHandler, Handler};

/// A subscriber's callback, as [`crate::Bus::subscribe`] or [`crate::Bus::subscribe_bytes`]
/// took it.
pub(crate) enum AnyHandler {
    /// Gets an owned [`crate::Received`] (a backend that receives into its own buffer copies
    /// the payload, once per message).
    Owned(Handler),
    /// Borrows the payload (where the backend holds it, no copy).
    Bytes(BytesHandler),
}

/// Expands, inside a backend's `impl Bus`, to [`crate::Bus::subscribe`] and
/// [`crate::Bus::subscribe_bytes`], both through the backend's own
/// `fn subscribe_any(&self, pattern: &str, handler: AnyHandler) -> Result<Subscription, BusError>`.
macro_rules! subscribe_through_any {
    () => {
        fn subscribe(
            &self,
            pattern: &str,
            handler: $crate::Handler,
        ) -> Result<$crate::Subscription, $crate::BusError> {
            self.subscribe_any(pattern, $crate::handler::AnyHandler::Owned(handler))
        }

        fn subscribe_bytes(
            &self,
            pattern: &str,
            handler: $crate::BytesHandler,
        ) -> Result<$crate::Subscription, $crate::BusError> {
            self.subscribe_any(pattern, $crate::handler::AnyHandler::Bytes(handler))
        }
    };
}
pub(crate) use subscribe_through_any;
