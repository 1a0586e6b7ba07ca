//! Service names, all under one configurable prefix (default `sonnplan/`).

/// The default prefix of every sonnplan service name.
pub const DEFAULT_PREFIX: &str = "sonnplan/";

/// The service names under one prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    /// The prefix, ending in `/`.
    pub prefix: String,
}

impl Default for ServiceNames {
    fn default() -> Self {
        Self::new(DEFAULT_PREFIX)
    }
}

impl ServiceNames {
    /// Names under `prefix`; a missing trailing `/` is added.
    pub fn new(prefix: &str) -> Self {
        let mut p = prefix.to_string();
        if !p.ends_with('/') {
            p.push('/');
        }
        Self { prefix: p }
    }

    /// Request-response `PlanRequest` → `PlanResponse`.
    pub fn plan(&self) -> String {
        format!("{}plan", self.prefix)
    }

    /// Event a client notifies after sending a plan or status request
    /// (wakes an event-driven server).
    pub fn request_event(&self) -> String {
        format!("{}plan/req", self.prefix)
    }

    /// Per-client response event the server notifies after replying to a
    /// request whose `reply_token` is `token` (one service per client, since
    /// `notify()` wakes every listener of a service).
    pub fn response_event(&self, token: u64) -> String {
        format!("{}plan/resp/{token:016x}", self.prefix)
    }

    /// Request-response `StatusRequest` → `StatusResponse`.
    pub fn status(&self) -> String {
        format!("{}status", self.prefix)
    }

    /// Publish-subscribe `GraphNotice` (hot-swap notices, history 1) and the
    /// event of the same name notified after each (see [`crate::swap`]).
    /// `status()` likewise names both the request-response status and the
    /// publish-subscribe `SwapState`.
    pub fn graph(&self) -> String {
        format!("{}graph", self.prefix)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_under_prefix() {
        let n = ServiceNames::new("x/y");
        assert_eq!(n.plan(), "x/y/plan");
        assert_eq!(n.request_event(), "x/y/plan/req");
        assert_eq!(n.response_event(255), "x/y/plan/resp/00000000000000ff");
        assert_eq!(ServiceNames::default().status(), "sonnplan/status");
    }
}
