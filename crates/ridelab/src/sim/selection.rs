//! Which channels a run's time-series files hold, and how densely (`[output]` of a
//! scenario). Metrics use every channel at every output sample unless the scenario says
//! `output.metrics = "selected"` (`Scenario::metric_channels`).

use super::Channel;
use crate::error::{Error, Result};

/// The columns written (indices into the plant's channels, in channel order) and the
/// decimation: every `decimation`-th output sample, t = 0 first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputSelection {
    pub columns: Vec<usize>,
    pub decimation: u64,
}

/// Whether `name` matches `pattern`, where `*` matches any run of characters (empty
/// included) and every other character (`?` too) only itself: `body.*`, `*.tire_force`.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    // Greedy matching with backtracking to the last `*` (linear in practice).
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < n.len() {
        if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if i < p.len() && p[i] == n[j] {
            i += 1;
            j += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

impl OutputSelection {
    /// Every channel, every sample.
    pub fn all(n_channels: usize) -> Self {
        OutputSelection {
            columns: (0..n_channels).collect(),
            decimation: 1,
        }
    }

    /// The selection of `patterns` (default: every channel) with `decimation` (default
    /// 1). Errors name `output.channels[i]` for a pattern that matches no channel (with
    /// the channels there are) and `output.decimation` for a value below 1.
    pub fn new(
        channels: &[Channel],
        patterns: Option<&[String]>,
        decimation: Option<i64>,
    ) -> Result<Self> {
        let decimation = match decimation {
            None => 1,
            Some(d) if d >= 1 => d as u64,
            Some(d) => {
                return Err(Error::invalid(
                    "output.decimation",
                    format!("must be an integer ≥ 1 (write every n-th output sample), got {d}"),
                ))
            }
        };
        let Some(patterns) = patterns else {
            return Ok(OutputSelection {
                decimation,
                ..Self::all(channels.len())
            });
        };
        if patterns.is_empty() {
            return Err(Error::invalid(
                "output.channels",
                "is empty; give at least one pattern (\"*\" for every channel) or leave it out",
            ));
        }
        for (i, p) in patterns.iter().enumerate() {
            if !channels.iter().any(|c| glob_match(p, &c.name)) {
                let names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
                return Err(Error::invalid(
                    format!("output.channels[{i}]"),
                    format!(
                        "`{p}` matches no channel (`*` matches any run of characters); the model's channels: {}",
                        names.join(", ")
                    ),
                ));
            }
        }
        Ok(OutputSelection {
            columns: channels
                .iter()
                .enumerate()
                .filter(|(_, c)| patterns.iter().any(|p| glob_match(p, &c.name)))
                .map(|(j, _)| j)
                .collect(),
            decimation,
        })
    }

    /// The samples written out of `samples` output samples: ⌈samples / decimation⌉.
    pub fn written_samples(&self, samples: usize) -> usize {
        samples.div_ceil(self.decimation as usize)
    }

    /// Whether output sample `k` (0-based) is written.
    pub fn keeps(&self, k: u64) -> bool {
        k.is_multiple_of(self.decimation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_match_runs_of_characters() {
        assert!(glob_match("body.*", "body.heave_acc"));
        assert!(glob_match("*.tire_force", "fl.tire_force"));
        assert!(!glob_match("*.tire_force", "fl.tire_force.x"));
        assert!(glob_match("*", ""));
        assert!(glob_match("f*.*_force", "fl.damper_force"));
        assert!(!glob_match("f*.*_force", "rl.damper_force"));
        assert!(glob_match("a*b*c", "abbbc"));
        assert!(!glob_match("a*b*c", "abbb"));
        assert!(glob_match("body.heave", "body.heave"));
        assert!(!glob_match("body.heave", "body.heave_acc"));
    }

    #[test]
    fn selection_keeps_channel_order_and_names_bad_input() {
        let ch: Vec<Channel> = ["body.heave", "fl.travel", "fl.tire_force", "fr.tire_force"]
            .iter()
            .map(|n| Channel::new(*n, "m", "x"))
            .collect();
        let pats = vec!["*.tire_force".to_string(), "body.*".to_string()];
        let s = OutputSelection::new(&ch, Some(&pats), Some(10)).expect("selection");
        assert_eq!(s.columns, vec![0, 2, 3]);
        assert_eq!(s.written_samples(1001), 101);
        assert_eq!(s.written_samples(1000), 100);
        assert!(s.keeps(20) && !s.keeps(21));
        let bad = vec!["body.*".to_string(), "seat.*".to_string()];
        match OutputSelection::new(&ch, Some(&bad), None) {
            Err(Error::Invalid { path, message }) => {
                assert_eq!(path, "output.channels[1]");
                assert!(message.contains("fl.travel"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        assert!(OutputSelection::new(&ch, None, Some(0)).is_err());
        assert!(OutputSelection::new(&ch, Some(&[]), None).is_err());
        assert_eq!(
            OutputSelection::new(&ch, None, None).expect("all"),
            OutputSelection::all(4)
        );
    }
}
