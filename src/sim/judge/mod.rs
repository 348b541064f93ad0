//! What the solver is judged by: the metrics and the exact counts of crossings, which
//! share no code with the contact stages they judge.

pub(crate) mod intersect;
pub(crate) mod metrics;
