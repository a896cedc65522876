//! The pipeline's joint-state history must hold every joint state the node's input queue can
//! deliver in one burst, plus the 16 a source may run ahead of the EMG (see
//! `rt_node::pipeline::JOINT_HISTORY`). The pipeline cannot import `ipc` (it sits below it), so
//! the two numbers meet here.

use rt_node::ipc::ServiceSettings;
use rt_node::pipeline::JOINT_HISTORY;

#[test]
fn the_joint_history_holds_a_full_joint_state_queue_and_a_lead_of_16() {
    assert!(
        JOINT_HISTORY >= ServiceSettings::JOINT_STATE.subscriber_max_buffer_size + 16,
        "JOINT_HISTORY = {JOINT_HISTORY}, queue = {}",
        ServiceSettings::JOINT_STATE.subscriber_max_buffer_size
    );
}
