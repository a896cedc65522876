//! ns per input sample of the whole per-channel chain (fault check, band-pass, rectification,
//! envelope, MVC normalisation) for 6 and 16 channels, f32 and f64, at 2 kHz. Frames of 32
//! samples arrive sample-major, as in `EmgFrame`: the bank gets each sample as the node hands
//! it over, a row padded to the frame's 16 channels. Target: ≤ 3 ns per channel-sample.
//!
//! Two rows per case: `channel_chain` runs one `ChannelChain` per channel (the biquad-based
//! reference), `bank` one `ChainBank` for all channels (several channels per SIMD
//! instruction, bit-equal to the former; its AVX2 kernel where the CPU has AVX2, else SSE2).
//!
//! Run: `cargo bench --bench filter_chain`. Criterion reports time per frame of 32 samples ×
//! N channels; the throughput line gives channel-samples per second.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use emg_filter::{ChainBank, ChainConfig, ChannelChain, Sample};

const FS_HZ: f64 = 2000.0;
const FRAME: usize = 32;

fn frame<T: Sample>(channels: usize) -> Vec<T> {
    (0..FRAME * channels)
        .map(|i| T::from_f64(1e-4 * ((i as f64) * 0.37).sin()))
        .collect()
}

/// Row width of an `EmgFrame` (its `MAX_CHANNELS`): the rows the node hands the bank.
const ROW: usize = 16;

/// The same samples in rows of [`ROW`] values, zero past `channels`, as in an `EmgFrame`.
fn padded_rows<T: Sample>(samples: &[T], channels: usize) -> Vec<T> {
    samples
        .chunks_exact(channels)
        .flat_map(|row| {
            let mut padded = vec![T::zero(); ROW];
            padded[..channels].copy_from_slice(row);
            padded
        })
        .collect()
}

fn bench_type<T: Sample>(c: &mut Criterion, type_name: &str) {
    let mut group = c.benchmark_group(format!("filter_chain_{type_name}"));
    for channels in [6usize, 16] {
        let config = ChainConfig {
            mvc_v: Some(1e-3),
            ..ChainConfig::default()
        };
        let mut chains = vec![ChannelChain::<T>::new(&config, FS_HZ).unwrap(); channels];
        let samples = frame::<T>(channels);
        group.throughput(Throughput::Elements((FRAME * channels) as u64));
        group.bench_with_input(
            BenchmarkId::new("channel_chain", channels),
            &samples,
            |b, samples| {
                b.iter(|| {
                    let mut sum = T::zero();
                    for row in samples.chunks_exact(channels) {
                        for (chain, &x) in chains.iter_mut().zip(row) {
                            sum = sum + chain.process(x).excitation;
                        }
                    }
                    black_box(sum)
                })
            },
        );
        let mut bank = ChainBank::<T>::new(&config, FS_HZ, channels).unwrap();
        let padded = padded_rows(&samples, channels);
        group.bench_with_input(BenchmarkId::new("bank", channels), &padded, |b, samples| {
            b.iter(|| {
                let mut sum = T::zero();
                for row in samples.chunks_exact(ROW) {
                    bank.process(row);
                    for &u in bank.excitations() {
                        sum = sum + u;
                    }
                }
                black_box(sum)
            })
        });
    }
    group.finish();
}

fn chain_benches(c: &mut Criterion) {
    bench_type::<f32>(c, "f32");
    bench_type::<f64>(c, "f64");
}

criterion_group!(benches, chain_benches);
criterion_main!(benches);
