//! Workspace analysis (in progress).
/// Placeholder.
#[derive(Debug, Clone)]
pub struct Workspace;
/// Placeholder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorkspaceKind { Empty }
/// Placeholder.
#[derive(Debug, Clone, thiserror::Error)]
#[error("x")]
pub struct WorkspaceError;
