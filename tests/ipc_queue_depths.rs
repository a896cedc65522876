//! The pipeline's joint-state history must hold every joint state the node's input queue can
//! deliver in one burst, plus the 16 a source may run ahead of the EMG (see
//! `rt_node::pipeline::JOINT_HISTORY`). The pipeline cannot import `ipc` (it sits below it), so
//! the two numbers meet here, in a check the compiler makes: a shorter history fails the build
//! of this test.

use rt_node::ipc::ServiceSettings;
use rt_node::pipeline::JOINT_HISTORY;

const _: () = assert!(
    JOINT_HISTORY >= ServiceSettings::JOINT_STATE.subscriber_max_buffer_size + 16,
    "JOINT_HISTORY must hold the joint-state queue plus a lead of 16"
);
