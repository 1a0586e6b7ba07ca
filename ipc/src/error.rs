//! One error for a failed iceoryx2 call, shared by the client here and by
//! the service, the loader and the publisher in `sonnplan`: which call
//! failed, with iceoryx2's own error kept as the source.

use std::borrow::Cow;

use thiserror::Error;

/// An iceoryx2 call failed.
#[derive(Debug, Error)]
#[error("iceoryx2 {what} failed: {source}")]
pub struct IpcError {
    /// Which call (and on what, where it helps).
    pub what: Cow<'static, str>,
    /// iceoryx2's error.
    #[source]
    pub source: Box<dyn std::error::Error + Send + Sync>,
}

impl IpcError {
    /// `what` failed with `source`.
    pub fn new(
        what: impl Into<Cow<'static, str>>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        IpcError {
            what: what.into(),
            source: Box::new(source),
        }
    }
}

/// The `map_err` adapter of an iceoryx2 call: `.map_err(ipc_err("node creation"))`.
pub fn ipc_err<E: std::error::Error + Send + Sync + 'static>(
    what: &'static str,
) -> impl FnOnce(E) -> IpcError {
    move |e| IpcError::new(what, e)
}

/// The iceoryx2 service name `s`, or the error naming it.
pub fn service_name(s: &str) -> Result<iceoryx2::prelude::ServiceName, IpcError> {
    iceoryx2::prelude::ServiceName::new(s)
        .map_err(|e| IpcError::new(format!("service name {s:?}"), e))
}
