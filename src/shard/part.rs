//! Which part of a run a process computes: `--shard I/N`, or the index and count a batch
//! scheduler gives its array tasks (Slurm job arrays, Kubernetes indexed jobs).

use crate::error::{Error, Result};
use std::ops::Range;

/// Most parts of one run.
pub const MAX_PARTS: u32 = 100_000;

/// Part `index` (0-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Part {
    /// Which part, 0..count.
    pub index: u32,
    /// Number of parts.
    pub count: u32,
}

impl Part {
    /// Reads `I/N` (0 <= I < N <= [`MAX_PARTS`]).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] naming `--shard`.
    pub fn parse(text: &str) -> Result<Part> {
        let bad = || Error::OutOfRange {
            field: "--shard".into(),
            value: text.into(),
            allowed: format!("I/N with 0 <= I < N <= {MAX_PARTS}, e.g. 3/8"),
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (i, n): (u32, u32) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        Part::new(i, n).ok_or_else(bad)
    }

    /// Part `index` of `count`, if `index < count <= MAX_PARTS`.
    pub fn new(index: u32, count: u32) -> Option<Part> {
        (index < count && count <= MAX_PARTS).then_some(Part { index, count })
    }

    /// The part a scheduler's environment names: Slurm's `SLURM_ARRAY_TASK_ID` minus
    /// `SLURM_ARRAY_TASK_MIN` (0 when unset) of `SLURM_ARRAY_TASK_COUNT`, or Kubernetes'
    /// `JOB_COMPLETION_INDEX` of `count` (`--shard-count`; Kubernetes does not tell the
    /// count), with the variables it came from, in words. `None` outside an array job.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] naming the variable when it is not a valid index, or when
    /// `JOB_COMPLETION_INDEX` is set without a count.
    pub fn from_env(
        var: impl Fn(&str) -> Option<String>,
        count: Option<u32>,
    ) -> Result<Option<(Part, &'static str)>> {
        let num = |name: &str| -> Result<Option<u32>> {
            match var(name) {
                None => Ok(None),
                Some(v) => v.trim().parse().map(Some).map_err(|_| Error::OutOfRange {
                    field: name.into(),
                    value: v.clone(),
                    allowed: "a whole number".into(),
                }),
            }
        };
        let (index, count, from) = if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let n = match count {
                Some(n) => n,
                None => num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| Error::OutOfRange {
                    field: "SLURM_ARRAY_TASK_COUNT".into(),
                    value: "unset".into(),
                    allowed: "the array's task count (or give --shard-count)".into(),
                })?,
            };
            let from = match count {
                Some(_) => "SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN of --shard-count",
                None => "SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT",
            };
            (id.checked_sub(min), n, from)
        } else if let Some(i) = num("JOB_COMPLETION_INDEX")? {
            let n = count.ok_or_else(|| Error::OutOfRange {
                field: "--shard-count".into(),
                value: "missing".into(),
                allowed: "the job's completions, needed with JOB_COMPLETION_INDEX".into(),
            })?;
            (Some(i), n, "JOB_COMPLETION_INDEX of --shard-count")
        } else {
            return Ok(None);
        };
        let field = from.split(" of ").next().unwrap_or(from);
        match index.and_then(|i| Part::new(i, count)) {
            Some(p) => Ok(Some((p, from))),
            None => Err(Error::OutOfRange {
                field: field.into(),
                value: format!("{index:?} of {count}"),
                allowed: format!("0 <= index < count <= {MAX_PARTS}"),
            }),
        }
    }

    /// This part's share of `n` items: `n I / N .. n (I + 1) / N` (sizes differ by at most
    /// one; the parts of all I cover 0..n once, in order; empty for some I when N > n).
    pub fn range(&self, n: u64) -> Range<u64> {
        let at = |i: u64| n * i / self.count as u64;
        at(self.index as u64)..at(self.index as u64 + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: ranges and environments worked out by hand.
    #[test]
    fn parts_cover_the_items_once_and_come_from_the_scheduler() {
        let p = |i, n| Part::new(i, n).unwrap();
        assert_eq!(p(0, 3).range(10), 0..3);
        assert_eq!(p(1, 3).range(10), 3..6);
        assert_eq!(p(2, 3).range(10), 6..10);
        assert_eq!(p(4, 8).range(3), 1..1);
        assert_eq!(p(5, 8).range(3), 1..2);
        assert_eq!(Part::parse("3/8").unwrap(), p(3, 8));
        for bad in ["8/8", "3", "a/8", "-1/8", "0/0"] {
            let e = Part::parse(bad).unwrap_err().to_string();
            assert!(e.contains("--shard"), "{bad}: {e}");
        }
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "12"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ]);
        let part = |e: Result<Option<(Part, &str)>>| e.unwrap().map(|(p, _)| p);
        assert_eq!(part(Part::from_env(slurm, None)), Some(p(2, 8)));
        let (_, from) = Part::from_env(slurm, None).unwrap().unwrap();
        assert!(from.starts_with("SLURM_ARRAY_TASK_ID"), "{from}");
        assert_eq!(part(Part::from_env(slurm, Some(4))), Some(p(2, 4)));
        let k8s = env(&[("JOB_COMPLETION_INDEX", "5")]);
        assert_eq!(part(Part::from_env(k8s, Some(6))), Some(p(5, 6)));
        let e = Part::from_env(k8s, None).unwrap_err().to_string();
        assert!(e.contains("--shard-count"), "{e}");
        assert_eq!(part(Part::from_env(env(&[]), None)), None);
    }
}
