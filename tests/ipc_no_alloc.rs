//! The 1 kHz loop, publishing, makes zero calls into the system allocator.
//!
//! iceoryx2 0.10's `Publisher::loan_uninit` allocates: `SampleMutUninit::new` builds a
//! `ChunkMutSharedState`, an `Rc::new` per loan. The first test proves that (so the second is
//! not vacuous); the second runs the real loop for 10 000 ticks and counts only the calls that
//! get past the real-time pool to the (counting) system allocator.

mod ipc_support;

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use emg_elbow_suite::counting_alloc::{thread_allocations, CountingAllocator};
use rt_node::ipc::{
    create_node, InputSubscriber, NotifyingPublisher, PublisherRole, ServiceSettings,
};
use rt_node::messages::{EmgFrame, JointState, TorqueSample};
use rt_node::rt::pool::{mark_current_thread_real_time, pool_stats, RtPoolAllocator};
use rt_node::rt::{spawn_rt_loop, TickHandler, TickInfo};

/// The pool in front of the counting allocator: `thread_allocations` counts exactly the calls
/// that reach the system allocator.
#[global_allocator]
static GLOBAL: RtPoolAllocator<CountingAllocator> = RtPoolAllocator::new(CountingAllocator);

const SAMPLES: u64 = 1_000;

/// Publishes `SAMPLES` torque samples from a fresh thread and returns the system-allocator
/// calls that thread made while doing so.
fn system_allocations_while_publishing(test: &str, mark_real_time: bool) -> u64 {
    let service = ipc_support::unique_service(test, "elbow/torque");
    std::thread::spawn(move || {
        let (node, _) = create_node("rt-node-test-publisher").unwrap();
        let publisher = NotifyingPublisher::<TorqueSample>::create(
            &node,
            &service,
            &ServiceSettings::TORQUE,
            PublisherRole::Exclusive,
        )
        .unwrap();
        let subscriber =
            InputSubscriber::<TorqueSample>::create(&node, &service, &ServiceSettings::TORQUE)
                .unwrap();
        // one warm-up round trip: the subscriber connects to the publisher's data segment
        publisher.publish(&TorqueSample::default()).unwrap();
        subscriber.receive_each(|_| {});
        if mark_real_time {
            mark_current_thread_real_time();
        }
        let before = thread_allocations();
        for seq in 0..SAMPLES {
            let sample = TorqueSample {
                seq,
                ..TorqueSample::default()
            };
            assert_eq!(publisher.publish(&sample), Ok(1));
        }
        let allocations = thread_allocations() - before;
        let mut received = 0;
        subscriber.receive_each(|_| received += 1);
        assert!(received > 0, "the samples must really have been delivered");
        allocations
    })
    .join()
    .unwrap()
}

#[test]
fn loan_uninit_allocates_per_sample_unless_the_thread_uses_the_pool() {
    let unmarked = system_allocations_while_publishing("loan_unmarked", false);
    eprintln!("loan_uninit+send+notify on a normal thread: {unmarked} system allocations for {SAMPLES} samples");
    assert!(
        unmarked >= SAMPLES,
        "iceoryx2 no longer allocates per loan ({unmarked} for {SAMPLES}): the pool may be unnecessary"
    );
    let served_before = pool_stats().served;
    let marked = system_allocations_while_publishing("loan_marked", true);
    eprintln!("the same on a thread marked real-time: {marked} system allocations");
    assert_eq!(marked, 0);
    assert!(pool_stats().served - served_before >= SAMPLES);
}

const TICKS: u64 = 10_000;

/// Touches every sample it is given and reports the thread's system-allocator count at the
/// first tick and at tick `TICKS`, so the window covers `TICKS` full ticks with publishing.
struct CountingHandler {
    at_first_tick: Arc<AtomicU64>,
    at_last_tick: Arc<AtomicU64>,
    emg_sum_v: f64,
}

impl TickHandler for CountingHandler {
    fn on_emg_frame(&mut self, frame: &EmgFrame) {
        for s in 0..frame.samples_in_use() {
            self.emg_sum_v += frame.sample_row(s).unwrap_or(&[]).iter().sum::<f32>() as f64;
        }
    }

    fn on_tick(&mut self, tick: &TickInfo, joint: Option<&JointState>, out: &mut TorqueSample) {
        out.torque_nm = tick.seq as f64 * 0.001;
        out.angle_rad = joint.map_or(0.0, |j| j.angle_rad);
        out.emg_t_ns = tick.scheduled_ns;
        if tick.seq == 0 {
            self.at_first_tick
                .store(thread_allocations(), Ordering::Relaxed);
        }
        if tick.seq == TICKS {
            self.at_last_tick
                .store(thread_allocations(), Ordering::Relaxed);
        }
    }
}

#[test]
fn rt_loop_calls_the_system_allocator_zero_times_over_10000_ticks() {
    let mut config = ipc_support::loop_config("no_alloc_loop");
    config.max_ticks = Some(TICKS + 1);
    let feeder = ipc_support::InputFeeder::start(&config);
    // A subscriber and an event listener on the torque service, so that send and notify do
    // their full work every tick.
    let (node, _) = create_node("rt-node-test-torque-reader").unwrap();
    let torque = InputSubscriber::<TorqueSample>::create(
        &node,
        &config.torque_service,
        &ServiceSettings::TORQUE,
    )
    .unwrap();
    let listener = rt_node::ipc::open_or_create_event(&node, &config.torque_service)
        .unwrap()
        .listener_builder()
        .create()
        .unwrap();
    let at_first_tick = Arc::new(AtomicU64::new(u64::MAX));
    let at_last_tick = Arc::new(AtomicU64::new(u64::MAX));
    let fallbacks_before = pool_stats().fallbacks;
    let handle = spawn_rt_loop(
        config,
        CountingHandler {
            at_first_tick: at_first_tick.clone(),
            at_last_tick: at_last_tick.clone(),
            emg_sum_v: 0.0,
        },
    )
    .unwrap();
    let mut received = 0u64;
    let mut next_seq = 0u64;
    while !handle.is_finished() {
        let _ = listener.timed_wait(|_| {}, core::time::Duration::from_millis(10));
        torque.receive_each(|s| {
            assert_eq!(s.seq, next_seq, "torque samples lost or reordered");
            next_seq += 1;
            received += 1;
        });
    }
    let stats = handle.stats().clone();
    let pipeline = handle.join().unwrap();
    torque.receive_each(|_| received += 1);
    feeder.stop();

    let allocations = at_last_tick.load(Ordering::Relaxed) - at_first_tick.load(Ordering::Relaxed);
    let snap = stats.snapshot();
    eprintln!(
        "{TICKS} ticks: {allocations} system allocations on the loop thread; {received} samples received; \
         {} EMG frames; pool fallbacks {}; stats {snap:?}",
        snap.emg_frames,
        pool_stats().fallbacks - fallbacks_before
    );
    assert_eq!(
        allocations, 0,
        "the loop thread called the system allocator"
    );
    assert_eq!(snap.ticks, TICKS + 1);
    assert_eq!(snap.publish_errors, 0);
    assert_eq!(received, TICKS + 1, "every published sample must arrive");
    assert!(
        snap.emg_frames > 0 && pipeline.emg_sum_v != 0.0,
        "the inputs must have flowed"
    );
}
