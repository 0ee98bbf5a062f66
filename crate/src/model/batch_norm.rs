//! BatchNorm as the network applies it: in training, the batch's statistics (composed of tensor
//! operations, see [`train`]'s note), or, while a training step's batch is split between two
//! replicas, the whole batch's statistics shared between them; in inference, burn's layer.
//!
//! A replica's thread sets its [`StatsLink`] with [`sharing`]. Each layer in training then sends
//! its share's per-channel mean and variance to the other replica and receives the other's, and
//! both normalise with the combined statistics, so the forward is the whole batch's (to the
//! rounding of the sums) and both replicas update the running statistics with the same values.
//! The gradient flows through the share's own statistics only, with the combined ones held
//! constant: batch renormalisation's (Ioffe 2017) correction `r = sigma_share / sigma`,
//! `d = (mu_share - mu) / sigma`.

use burn::nn::BatchNorm;
use burn::prelude::*;
use std::cell::RefCell;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};

/// One share's statistics of one layer: elements per channel, their mean and biased variance.
#[derive(Clone, Debug)]
struct Moments {
    count: usize,
    mean: Vec<f64>,
    variance: Vec<f64>,
}

impl Moments {
    /// The statistics of two shares' elements together, from each share's (Chan's parallel
    /// formula). Both replicas combine them in rank order, so both get the same numbers.
    fn combine(&self, other: &Moments) -> Moments {
        let count = self.count + other.count;
        let (a, b) = (self.count as f64 / count as f64, other.count as f64 / count as f64);
        let mean: Vec<f64> =
            self.mean.iter().zip(&other.mean).map(|(x, y)| a * x + b * y).collect();
        let variance = (0..mean.len())
            .map(|c| {
                let (dx, dy) = (self.mean[c] - mean[c], other.mean[c] - mean[c]);
                a * (self.variance[c] + dx * dx) + b * (other.variance[c] + dy * dy)
            })
            .collect();
        Moments { count, mean, variance }
    }
}

/// One replica's end of the pair that shares BatchNorm statistics.
#[derive(Debug)]
pub struct StatsLink {
    rank: usize,
    to_peer: Sender<Moments>,
    from_peer: Mutex<Receiver<Moments>>,
}

/// The two ends, ranks 0 and 1.
pub fn links() -> (Arc<StatsLink>, Arc<StatsLink>) {
    let (to_1, from_0) = channel();
    let (to_0, from_1) = channel();
    let link = |rank, to_peer, from_peer| {
        Arc::new(StatsLink { rank, to_peer, from_peer: Mutex::new(from_peer) })
    };
    (link(0, to_1, from_1), link(1, to_0, from_0))
}

impl StatsLink {
    /// Sends this share's statistics and returns the whole batch's, or this share's alone if the
    /// other replica has stopped (the trainer then fails the step when it waits for the other's
    /// gradients, `TrainError::Replica`).
    fn exchange(&self, mine: &Moments) -> Moments {
        let theirs = self
            .to_peer
            .send(mine.clone())
            .ok()
            .and_then(|()| self.from_peer.lock().ok().and_then(|inbox| inbox.recv().ok()));
        match (theirs, self.rank) {
            (None, _) => mine.clone(),
            (Some(theirs), 0) => mine.combine(&theirs),
            (Some(theirs), _) => theirs.combine(mine),
        }
    }
}

thread_local! {
    static LINK: RefCell<Option<Arc<StatsLink>>> = const { RefCell::new(None) };
}

/// Runs `f` with every BatchNorm layer it trains on this thread sharing statistics through `link`.
pub fn sharing<R>(link: &Arc<StatsLink>, f: impl FnOnce() -> R) -> R {
    /// Clears the link when `f` returns or unwinds.
    struct Unset;
    impl Drop for Unset {
        fn drop(&mut self) {
            LINK.with(|l| l.borrow_mut().take());
        }
    }
    LINK.with(|l| *l.borrow_mut() = Some(link.clone()));
    let _unset = Unset;
    f()
}

/// `bn` applied to `x`: in training over the batch's statistics, or the whole batch's when this
/// thread is [`sharing`]; `bn.forward(x)` (the running statistics) otherwise.
///
/// # Shapes
/// `x: [B, C, ...]` -> `[B, C, ...]`.
pub fn batch_norm<const D: usize>(bn: &BatchNorm, x: Tensor<D>) -> Tensor<D> {
    // Inference (the page's path) never looks for a link.
    let training = x.device().is_autodiff() && bn.training.is_enabled();
    let dims = x.dims();
    if !training || x.shape().num_elements() == 0 {
        return bn.forward(x);
    }
    let link = LINK.with(|l| l.borrow().clone());
    let points = x.shape().num_elements() / (dims[0] * dims[1]);
    train(bn, x.reshape([dims[0], dims[1], points]), link.as_deref()).reshape(dims)
}

/// A [C] tensor as numbers.
fn numbers(t: Tensor<1>) -> Vec<f64> {
    t.into_data().iter::<f32>().map(f64::from).collect()
}

/// `bn`'s training forward: `x` normalised by the batch's per-channel mean and biased variance,
/// which the running statistics then take in as burn's layer does. With a `link`, the statistics
/// are the whole batch's: the share is normalised by its own, then `r` and `d` (constants) move
/// it to the whole batch's.
///
/// # Shapes
/// `x: [B, C, L]` -> `[B, C, L]`.
// NOTE: composed of tensor operations rather than burn's fused `batch_norm_train`: its default
// (flex has no kernel of its own) swaps the batch and channel axes to reduce, a copy of the
// activation twice in the forward and twice in the backward. These sums over the point axis, then
// the batch's, copy nothing. Forward and backward of [8, 32, 8192] (a set abstraction's grouped
// features), 3 repeats of 30 interleaved runs on this machine: 41-60 ms fused, 21-32 composed. The
// values agree with the fused op's to rounding.
fn train(bn: &BatchNorm, x: Tensor<3>, link: Option<&StatsLink>) -> Tensor<3> {
    let device = x.device();
    let [b, channels, l] = x.dims();
    let count = b * l;
    let per_channel = |t: Tensor<3>| t.sum_dim(2).sum_dim(0).div_scalar(count as f64); // [1, C, 1]
    let mean = per_channel(x.clone());
    let centred = x - mean.clone();
    let variance = per_channel(centred.clone().powi_scalar(2));
    let inv_std = variance.clone().add_scalar(bn.epsilon).sqrt().recip();
    let gamma = bn.gamma.val().reshape([1, channels, 1]);
    let beta = bn.beta.val().reshape([1, channels, 1]);
    let flat = |t: Tensor<3>| t.detach().reshape([channels]);
    let (scale, shift, whole_mean, whole_variance) = match link {
        None => (gamma * inv_std, beta, flat(mean), flat(variance)),
        Some(link) => {
            let mine =
                Moments { count, mean: numbers(flat(mean)), variance: numbers(flat(variance)) };
            let whole = link.exchange(&mine);
            let std = |v: f64| (v + bn.epsilon).sqrt();
            let tensor = |values: Vec<f64>| {
                let values: Vec<f32> = values.into_iter().map(|v| v as f32).collect();
                Tensor::<1>::from_data(TensorData::new(values, [channels]), &device)
            };
            let r = (0..channels).map(|c| std(mine.variance[c]) / std(whole.variance[c])).collect();
            let d = (0..channels)
                .map(|c| (mine.mean[c] - whole.mean[c]) / std(whole.variance[c]))
                .collect();
            let (r, d) = (tensor(r).reshape([1, channels, 1]), tensor(d).reshape([1, channels, 1]));
            let scale = gamma.clone() * inv_std * r;
            (scale, gamma * d + beta, tensor(whole.mean), tensor(whole.variance))
        }
    };
    let momentum = bn.momentum;
    let running = |state: &burn::module::RunningState<Tensor<1>>, value: Tensor<1>| {
        let old = state.value_sync().to_device(&device);
        state.update(old.mul_scalar(1.0 - momentum).add(value.mul_scalar(momentum)).detach());
    };
    running(&bn.running_mean, whole_mean);
    running(&bn.running_var, whole_variance);
    centred * scale + shift
}

#[cfg(test)]
// Native only: training (autodiff, the optimizer) is not in the wasm build.
#[cfg(not(target_arch = "wasm32"))]
mod tests {
    use super::*;
    use burn::module::Module;
    use burn::nn::BatchNormConfig;
    use burn::optim::GradientsParams;
    use std::ops::Range;

    /// A batch of 4 clouds, 3 channels, 5 points, far from zero mean and unit variance.
    fn batch(device: &Device) -> Tensor<3> {
        let values: Vec<f32> =
            (0..60).map(|k| ((k * 37 % 23) as f32 - 4.0) * (1.0 + (k % 3) as f32)).collect();
        Tensor::from_data(TensorData::new(values, [4, 3, 5]), device)
    }

    fn close(a: &[f32], b: &[f32], tolerance: f32) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tolerance)
    }

    fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_to_vec().unwrap()
    }

    /// A layer of 3 channels whose gamma is not 1.
    fn layer(device: &Device) -> BatchNorm {
        let mut bn = BatchNormConfig::new(3).init(device);
        bn.gamma = bn.gamma.map(|g| g.mul_scalar(1.5).detach().require_grad());
        bn
    }

    #[test]
    fn two_linked_halves_normalise_with_the_whole_batch() {
        let device = Device::flex().autodiff();
        let one = layer(&device);
        let whole = values(one.forward(batch(&device)));
        let one = one.valid();

        let halves = layer(&device);
        let (first, second) = links();
        let (x0, x1) = (batch(&device).narrow(0, 0, 2), batch(&device).narrow(0, 2, 2));
        let (y0, y1) = std::thread::scope(|scope| {
            let other = halves.clone().fork(&device);
            let handle = scope.spawn(move || sharing(&second, || batch_norm(&other, x1)));
            let y0 = sharing(&first, || batch_norm(&halves, x0));
            (y0, handle.join().unwrap())
        });
        let mut both = values(y0);
        both.extend(values(y1));
        assert!(close(&both, &whole, 1e-5), "{both:?} {whole:?}");
        // A half's own statistics differ, so a half alone normalises otherwise.
        let alone = values(layer(&device).forward(batch(&device).narrow(0, 0, 2)));
        assert!(!close(&alone, &both[..30], 1e-2));
        let halves = halves.valid();
        assert!(close(
            &values(halves.running_mean.value()),
            &values(one.running_mean.value()),
            1e-6
        ));
        assert!(close(&values(halves.running_var.value()), &values(one.running_var.value()), 1e-5));
    }

    #[test]
    fn the_halves_gamma_and_beta_gradients_sum_to_the_whole_batch() {
        let device = Device::flex().autodiff();
        // The loss weighs every output element differently, the same elements alike in both runs.
        let weights: Vec<f32> = (0..60).map(|k| (k % 7) as f32 - 3.0).collect();
        let weights = Tensor::<3>::from_data(TensorData::new(weights, [4, 3, 5]), &device);
        let grads = |bn: &BatchNorm, clouds: Range<usize>| {
            let (start, len) = (clouds.start, clouds.len());
            let x = batch(&device).narrow(0, start, len);
            let loss = (batch_norm(bn, x) * weights.clone().narrow(0, start, len)).sum();
            let g = GradientsParams::from_grads(loss.backward(), bn);
            let param = |p: &burn::module::Param<Tensor<1>>| {
                values(g.get::<1>(p.id).expect("a gradient").clone())
            };
            (param(&bn.gamma), param(&bn.beta))
        };
        let (gamma, beta) = grads(&layer(&device), 0..4);
        let (first, second) = links();
        let halves = layer(&device);
        let (g0, g1) = std::thread::scope(|scope| {
            let other = halves.clone().fork(&device);
            let handle = scope.spawn(move || sharing(&second, || grads(&other, 2..4)));
            let g0 = sharing(&first, || grads(&halves, 0..2));
            (g0, handle.join().unwrap())
        });
        let sum = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| x + y).collect::<Vec<_>>();
        assert!(close(&sum(&g0.0, &g1.0), &gamma, 1e-4), "{:?} {gamma:?}", sum(&g0.0, &g1.0));
        assert!(close(&sum(&g0.1, &g1.1), &beta, 1e-4));
    }

    #[test]
    fn a_layer_whose_other_replica_stopped_goes_on_with_its_own_statistics() {
        let device = Device::flex().autodiff();
        let (first, second) = links();
        drop(second);
        let x = || batch(&device).narrow(0, 0, 2);
        let ours = values(sharing(&first, || batch_norm(&layer(&device), x())));
        assert!(close(&ours, &values(layer(&device).forward(x())), 1e-5));
    }

    #[test]
    fn the_network_over_two_linked_halves_is_the_network_over_the_batch() {
        use crate::model::{BatchArrays, NetworkInput, SgrV2Config};
        let device = Device::flex().autodiff();
        let mut config = SgrV2Config::tiny();
        config.num_points = 256;
        let model = config.init(&device);
        let (clouds, n) = (4, 256);
        let draw = |len: usize, k: usize| -> Vec<f32> {
            (0..len)
                .map(|i| (((i * 7919 + k * 104729) % 1000) as f32 / 1000.0 - 0.5) * 1.6)
                .collect()
        };
        let (xyz, rgb) = (draw(clouds * n * 3, 1), draw(clouds * n * 3, 2));
        let proprio: Vec<f32> =
            (0..clouds).flat_map(|c| [(c % 2) as f32, 0.04, 0.04, 0.2 * c as f32]).collect();
        let input = |range: Range<usize>| {
            let (a, b) = (range.start, range.end);
            let arrays = BatchArrays {
                batch: b - a,
                xyz: &xyz[a * n * 3..b * n * 3],
                rgb: &rgb[a * n * 3..b * n * 3],
                normal: None,
                proprio: &proprio[a * 4..b * 4],
                semantic: None,
            };
            NetworkInput::from_arrays(&config, &arrays, &device).unwrap()
        };
        let whole = values(model.forward(&input(0..4)).translation);
        let (first, second) = links();
        let (a, b) = std::thread::scope(|scope| {
            let other = model.clone().fork(&device);
            let half = input(2..4);
            let handle = scope.spawn(move || sharing(&second, || other.forward(&half).translation));
            let a = sharing(&first, || model.forward(&input(0..2)).translation);
            (values(a), values(handle.join().unwrap()))
        });
        let halves: Vec<f32> = a.into_iter().chain(b).collect();
        assert!(close(&halves, &whole, 1e-5), "{halves:?} {whole:?}");
    }

    #[test]
    fn without_a_link_it_trains_as_burns_layer() {
        let device = Device::flex().autodiff();
        let (ours, burns) = (layer(&device), layer(&device));
        let x = batch(&device).require_grad();
        let (y, grads) = {
            let y = batch_norm(&ours, x.clone());
            let grads = (y.clone() * y.clone()).sum().backward();
            (y, grads)
        };
        let x_grad = values(x.grad(&grads).unwrap());
        let gamma_grad = values(ours.gamma.grad(&grads).unwrap());
        let x2 = batch(&device).require_grad();
        let y2 = burns.forward(x2.clone());
        let grads2 = (y2.clone() * y2.clone()).sum().backward();
        assert!(close(&values(y), &values(y2), 1e-5));
        assert!(close(&x_grad, &values(x2.grad(&grads2).unwrap()), 1e-4));
        assert!(close(&gamma_grad, &values(burns.gamma.grad(&grads2).unwrap()), 1e-4));
        let running = |bn: &BatchNorm| {
            [values(bn.running_mean.value()), values(bn.running_var.value())].concat()
        };
        assert!(close(&running(&ours), &running(&burns), 1e-5));
        // Inference is burn's layer, exactly.
        let (ours, burns) = (ours.valid(), burns.valid());
        let inference = Device::flex();
        assert_eq!(
            values(batch_norm(&ours, batch(&inference))),
            values(burns.forward(batch(&inference)))
        );
    }
}
