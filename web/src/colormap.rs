//! The colour scale of the weight view: viridis, from dark blue (a point's weight is the lowest of the
//! cloud) through green to yellow (the highest). Weights are a softmax over the points, a few of them
//! far above the rest, so the scale is logarithmic between the cloud's own minimum and maximum: it shows
//! where a head looks and how the rest falls off, whatever the softmax's temperature.

use wasm_bindgen::prelude::*;

/// Viridis at 9 evenly spaced stops (matplotlib's values, rounded to 8 bits).
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// The viridis colour at `t` in `[0, 1]` (clamped), linearly interpolated between the stops.
pub fn viridis(t: f32) -> [u8; 3] {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (VIRIDIS.len() - 1) as f32;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    std::array::from_fn(|c| {
        (f32::from(a[c]) + f * (f32::from(b[c]) - f32::from(a[c]))).round() as u8
    })
}

/// RGB bytes (3 per weight) for `weights`, on a log scale between their minimum and maximum (linear
/// when a weight is not positive).
///
/// # Shapes
/// `weights: [N]` -> `[N * 3]`
#[wasm_bindgen(js_name = weightColors)]
pub fn weight_colors(weights: &[f32]) -> Vec<u8> {
    let positive = weights.iter().all(|&w| w > 0.0 || !w.is_finite());
    let scaled: Vec<f32> =
        if positive { weights.iter().map(|w| w.ln()).collect() } else { weights.to_vec() };
    let weights = &scaled[..];
    let finite = weights.iter().copied().filter(|w| w.is_finite());
    let (lo, hi) =
        finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), w| (lo.min(w), hi.max(w)));
    let span = if hi > lo { hi - lo } else { 1.0 };
    weights.iter().flat_map(|&w| viridis((w - lo) / span)).collect()
}

/// The CSS `linear-gradient` stops of the scale, for the legend beside the view.
#[wasm_bindgen(js_name = viridisCss)]
pub fn viridis_css() -> String {
    let stops: Vec<String> = VIRIDIS
        .iter()
        .enumerate()
        .map(|(i, c)| format!("rgb({},{},{}) {:.1}%", c[0], c[1], c[2], i as f32 * 12.5))
        .collect();
    format!("linear-gradient(to right, {})", stops.join(", "))
}
