//! The sonnplan wire contract.
