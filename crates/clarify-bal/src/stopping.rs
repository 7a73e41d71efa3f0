//! When clarification ends (paper §III-E and the auto-stop ablation): the user approves the
//! planned trajectory, the budget B is spent, or the posterior differential entropy over the
//! candidate pool fails to decrease for `patience` consecutive rounds.

use serde::{Deserialize, Serialize};

/// Which stopping test runs besides the budget.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StopMode {
    /// Ask the user to approve the planned trajectory every round (the paper's main setting).
    #[default]
    Approval,
    /// Stop on an entropy plateau; the user is asked for approval only at the end.
    Auto,
    /// Ask exactly until the budget is spent.
    Budget,
}

/// What the auto-stop test compares from round to round.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EntropyScope {
    /// ½ log det(2πe Σ) over the whole candidate pool (the paper's measure).
    #[default]
    Total,
    /// The same divided by the number of candidates, so that a candidate set that grows or
    /// shrinks between rounds does not by itself move the measure.
    PerCandidate,
}

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The user approved the planned trajectory.
    Approved,
    /// B questions were asked.
    BudgetExhausted,
    /// The posterior entropy stopped decreasing.
    EntropyPlateau,
    /// No pool point other than the current best was left to ask about.
    NoChallenger,
}

/// The auto-stop test: counts rounds in which the entropy did not decrease by at least
/// `min_decrease` nats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EntropyPlateau {
    /// Consecutive non-decreasing rounds that end the episode (the paper uses two).
    pub patience: usize,
    /// A decrease smaller than this counts as none.
    pub min_decrease: f64,
    history: Vec<f64>,
    stalled: usize,
}

impl EntropyPlateau {
    /// A fresh test.
    pub fn new(patience: usize, min_decrease: f64) -> Self {
        EntropyPlateau {
            patience,
            min_decrease,
            history: Vec::new(),
            stalled: 0,
        }
    }

    /// Records this round's entropy and says whether the plateau test now fires.
    pub fn observe(&mut self, entropy: f64) -> bool {
        self.history.push(entropy);
        self.stalled = self
            .history
            .windows(2)
            .rev()
            .take_while(|w| w[1] >= w[0] - self.min_decrease)
            .count();
        self.patience > 0 && self.stalled >= self.patience
    }

    /// Forgets every round from `rounds` on (a round being recomputed).
    pub fn truncate(&mut self, rounds: usize) {
        self.history.truncate(rounds);
    }

    /// Entropies seen so far, one per round.
    pub fn history(&self) -> &[f64] {
        &self.history
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_rounds_without_decrease_stop_the_episode() {
        let mut p = EntropyPlateau::new(2, 1e-6);
        assert!(!p.observe(5.0));
        assert!(!p.observe(4.0));
        assert!(!p.observe(4.5));
        assert!(p.observe(4.5));
    }

    #[test]
    fn a_decrease_in_between_resets_the_count() {
        let mut p = EntropyPlateau::new(2, 1e-6);
        for (e, want) in [
            (5.0, false),
            (5.1, false),
            (4.0, false),
            (4.2, false),
            (3.0, false),
        ] {
            assert_eq!(p.observe(e), want, "at {e}");
        }
        assert_eq!(p.history().len(), 5);
    }

    #[test]
    fn decreases_below_the_threshold_count_as_none() {
        let mut p = EntropyPlateau::new(2, 0.1);
        p.observe(5.0);
        assert!(!p.observe(4.95));
        assert!(p.observe(4.9));
    }
}
