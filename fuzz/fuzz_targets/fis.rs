//! Arbitrary text through the FIS parser (`Fis::from_toml_str`: TOML, schema, ranges,
//! rules), then, for what is accepted, the inference at the corners, the centre and a few
//! points outside every input's universe: every output must be finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ridelab::fuzzy::Fis;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(mut fis) = Fis::from_toml_str(text) else {
        return;
    };
    let ranges: Vec<(f64, f64)> = fis.inputs().iter().map(|v| v.universe).collect();
    let n_out = fis.outputs().len();
    let mut out = vec![0.0; n_out];
    for pick in 0..7u32 {
        let x: Vec<f64> = ranges
            .iter()
            .enumerate()
            .map(|(j, &(lo, hi))| match (pick + j as u32) % 7 {
                0 => lo,
                1 => hi,
                2 => 0.5 * (lo + hi),
                3 => lo - (hi - lo),
                4 => hi + (hi - lo),
                5 => lo + 0.3 * (hi - lo),
                _ => 0.0,
            })
            .collect();
        if fis.eval(&x, &mut out).is_ok() {
            for (k, v) in out.iter().enumerate() {
                assert!(v.is_finite(), "output {k} = {v} at {x:?}");
            }
        }
    }
});
