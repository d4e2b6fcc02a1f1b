//! Tests of the controller and the node against a simulated joint.

mod joint;
mod node;
mod plant;
