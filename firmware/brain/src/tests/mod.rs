//! Tests over the brain and the firmware around it: the policy gait source driven by bus frames.

mod policy_gait;
mod roles;
