//! A yaw label with a period (`SgrV2Config::yaw_label_period_degrees`): the z-axis bins a period
//! apart are one class. The loss sums their probabilities before its cross-entropies and the
//! decoding reads the folded distribution, turning the yaw to the bin within half a period of a
//! gripper pointing down at yaw 0 (bin 0: Euler z = 180 degrees), where the experts fold it.
// NOTE: not the authors' (every bin its own class). A cube's grasp is the same every 90 degrees and
// the suite's experts fold it into +-45 (`ExpertYaw::TurnsModulo`); near the fold a point on a face
// whose normal folds to the other side sees a relative target 90 degrees away from its neighbours',
// and the one-hot target splits them (docs/studies/rotation.md, sections 22 and 23).

use burn::prelude::*;

/// Bins `[.., bins]` summed into their classes `[.., period]`: class `c` holds bins `c`, `c +
/// period`, ... (`bins` a multiple of `period`).
///
/// # Shapes
/// `probs: [R, bins]` -> `[R, period]`.
pub fn fold_probs(probs: Tensor<2>, period: usize) -> Tensor<2> {
    let [rows, bins] = probs.dims();
    probs.reshape([rows, bins / period, period]).sum_dim(1).reshape([rows, period])
}

/// [`fold_probs`] per point.
///
/// # Shapes
/// `probs: [B, N, bins]` -> `[B, N, period]`.
pub fn fold_point_probs(probs: Tensor<3>, period: usize) -> Tensor<3> {
    let [b, n, bins] = probs.dims();
    fold_probs(probs.reshape([b * n, bins]), period).reshape([b, n, period])
}

/// Bin labels as their classes.
///
/// # Shapes
/// `bins: [B]` -> `[B]`.
pub fn fold_labels(bins: Tensor<1, Int>, period: usize) -> Tensor<1, Int> {
    bins.remainder_scalar(period as i32)
}

/// The z-axis bin a yaw distribution decodes to: the most probable class of the folded
/// distribution, as the bin within half a period of bin 0 (`[-period / 2, period / 2)` modulo
/// `bins`).
///
/// # Shapes
/// `probs: [bins]`.
pub fn decode_bin(probs: &[f32], period: usize) -> usize {
    let bins = probs.len();
    let folded: Vec<f32> =
        (0..period).map(|c| probs.iter().skip(c).step_by(period).sum()).collect();
    let class =
        folded.iter().enumerate().fold(0, |best, (i, &p)| if p > folded[best] { i } else { best });
    let half = period / 2;
    let centred = ((class + half) % period) as i64 - half as i64;
    centred.rem_euclid(bins as i64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floats<const D: usize>(v: Vec<f32>, shape: [usize; D]) -> Tensor<D> {
        Tensor::from_data(TensorData::new(v, shape), &Device::default())
    }

    #[test]
    fn bins_a_period_apart_sum_into_one_class() {
        // 8 bins, period 4: bins 1 and 5 are class 1, bins 2 and 6 class 2.
        let p = vec![0.0, 0.3, 0.1, 0.0, 0.0, 0.4, 0.2, 0.0];
        let folded: Vec<f32> =
            fold_probs(floats(p.clone(), [1, 8]), 4).into_data().try_to_vec::<f32>().unwrap();
        let expected = [0.0, 0.7, 0.3, 0.0];
        assert!(folded.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-6), "{folded:?}");
        let points: Vec<f32> = fold_point_probs(floats([p.clone(), p].concat(), [1, 2, 8]), 4)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        assert!(points.chunks(4).all(|c| (c[1] - 0.7).abs() < 1e-6), "{points:?}");
        let labels =
            Tensor::<1, Int>::from_data(TensorData::new(vec![5, 70, 3], [3]), &Device::default());
        let classes: Vec<i64> =
            fold_labels(labels, 18).into_data().convert::<i64>().try_to_vec::<i64>().unwrap();
        assert_eq!(classes, vec![5, 16, 3]);
    }

    #[test]
    fn a_split_distribution_decodes_to_its_class_within_half_a_period_of_down() {
        // 72 bins, period 18 (a cube): 0.3 at bin 17 (85 degrees from down) and 0.3 at bin 71 (-5)
        // are class 17, which beats 0.4 at bin 2 (class 2); class 17 within +-45 is bin -1 = 71.
        let mut probs = vec![0.0; 72];
        probs[17] = 0.3;
        probs[71] = 0.3;
        probs[2] = 0.4;
        assert_eq!(decode_bin(&probs, 18), 71);
        // Without the split the single largest bin wins, moved into the window: bin 40 (20 degrees
        // past the opposite yaw) is class 4, bin 4.
        let mut probs = vec![0.01; 72];
        probs[40] = 0.5;
        assert_eq!(decode_bin(&probs, 18), 4);
        // The window's edge: class 9 (45 degrees) decodes to -45 degrees (bin 63).
        let mut probs = vec![0.0; 72];
        probs[9] = 1.0;
        assert_eq!(decode_bin(&probs, 18), 63);
        // A whole turn's period keeps the argmax.
        assert_eq!(decode_bin(&probs, 72), 9);
    }
}
