//! Tests over the brain and the firmware around it: the policy gait source driven by bus frames,
//! the axes' roles, faulted joints; and what the unit tests share.

mod faults;
mod policy_gait;
mod roles;

use snake_protocol::{Destination, ParamOp, ParamRequest, ParamResponse, ParamStatus};

/// A joint's Ok answer to `r`: the value written, or `read` for a read; `None` for a request to
/// all.
pub(crate) fn ok_answer(r: &ParamRequest, read: f32) -> Option<ParamResponse> {
    let Destination::Module(source) = r.dest else { return None };
    let (write, value) = match r.op {
        ParamOp::Write(v) => (true, v),
        ParamOp::Read => (false, read),
    };
    Some(ParamResponse { source, axis: r.axis, param: r.param, write, status: ParamStatus::Ok, value })
}
