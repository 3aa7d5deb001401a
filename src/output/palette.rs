//! The colours that tell cases apart, shared by the PNG plots and the viewer: case k of a run
//! (in the scene's order) is `case(k)` everywhere it is drawn.

/// Eight distinct colours (Tableau 10's first eight), sRGB.
pub const CASES: [[u8; 3]; 8] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

/// The colour of the `k`-th case (cycling after eight).
pub fn case(k: usize) -> [u8; 3] {
    CASES[k % CASES.len()]
}

/// A sequential colour map (viridis, sampled at nine stops) at `t` in [0, 1]: dark blue (low)
/// to yellow (high), ordered in lightness so a heat map reads in grey too.
pub fn sequential(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 45.0, 123.0],
        [61.0, 82.0, 139.0],
        [49.0, 111.0, 142.0],
        [38.0, 140.0, 141.0],
        [32.0, 168.0, 132.0],
        [74.0, 193.0, 109.0],
        [159.0, 217.0, 57.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    [c(0), c(1), c(2)]
}
