//! Groups of factors (SALib's `groups`): a named partition of a design's axes. A grouped
//! Saltelli design takes a group's columns from B together, a grouped Morris trajectory
//! moves a whole group in one step, and the indices are per group.

use super::sampler_error::SamplerError;

/// A partition of the factors into named groups (group order: first appearance).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Groups {
    pub names: Vec<String>,
    /// `of_factor[i]`: the group of factor `i`.
    pub of_factor: Vec<usize>,
}

impl Groups {
    /// Groups from one group name per factor (SALib's `problem["groups"]`).
    pub fn new(per_factor: &[&str]) -> Result<Groups, SamplerError> {
        let mut names: Vec<String> = Vec::new();
        let mut of_factor = Vec::with_capacity(per_factor.len());
        for (i, &g) in per_factor.iter().enumerate() {
            if g.trim().is_empty() {
                return Err(SamplerError::parameter(
                    "groups",
                    "group",
                    format!("\"\" for factor {i}"),
                    "name a group for every factor",
                ));
            }
            let idx = names.iter().position(|n| n == g).unwrap_or_else(|| {
                names.push(g.to_string());
                names.len() - 1
            });
            of_factor.push(idx);
        }
        if names.len() < 2 {
            return Err(SamplerError::parameter(
                "groups",
                "groups",
                names.len(),
                "use at least 2 groups (one group has all the variance)",
            ));
        }
        Ok(Groups { names, of_factor })
    }

    pub fn count(&self) -> usize {
        self.names.len()
    }

    pub fn factors(&self) -> usize {
        self.of_factor.len()
    }

    /// The factors of group `g`, ascending.
    pub fn members(&self, g: usize) -> Vec<usize> {
        (0..self.factors())
            .filter(|&i| self.of_factor[i] == g)
            .collect()
    }
}

impl Groups {
    /// The groups of axes labelled `labels` (one per axis; an axis without a label is a
    /// group of its own, named by its key), or `None` when no axis has a label.
    pub fn from_labels(
        labels: &[Option<String>],
        keys: &[&str],
    ) -> Result<Option<Groups>, SamplerError> {
        if labels.iter().all(Option::is_none) {
            return Ok(None);
        }
        let names: Vec<&str> = labels
            .iter()
            .zip(keys)
            .map(|(l, k)| l.as_deref().unwrap_or(k))
            .collect();
        Groups::new(&names).map(Some)
    }
}
