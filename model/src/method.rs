//! The five methods compared in the paper, with their ids (run names, JSON keys) and display
//! names (table columns, plot legends): the one registry of methods that the prompt kinds,
//! evaluation, tables and the command line read.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::ModelError;

/// A prompting scheme of the Decision Transformer (paper §4, Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Method {
    /// Task parameters plus a learned prompt: the full minimalist prompt (ours).
    TaskLearnedDt,
    /// Task parameters only (ours).
    TaskDt,
    /// An expert trajectory segment as prompt (Prompt-DT).
    TrajectoryDt,
    /// A learned prompt only.
    PureLearnedDt,
    /// No prompt.
    Dt,
}

impl Method {
    /// All methods in the paper's column order.
    pub const ALL: [Method; 5] = [
        Method::TaskLearnedDt,
        Method::TaskDt,
        Method::TrajectoryDt,
        Method::PureLearnedDt,
        Method::Dt,
    ];

    /// The id used in run directories and JSON: `task-learned-dt`, `task-dt`, ….
    pub fn id(self) -> &'static str {
        match self {
            Method::TaskLearnedDt => "task-learned-dt",
            Method::TaskDt => "task-dt",
            Method::TrajectoryDt => "trajectory-dt",
            Method::PureLearnedDt => "pure-learned-dt",
            Method::Dt => "dt",
        }
    }

    /// The name printed in tables and legends, as in the paper.
    pub fn display_name(self) -> &'static str {
        match self {
            Method::TaskLearnedDt => "Task-Learned-DT",
            Method::TaskDt => "Task-DT",
            Method::TrajectoryDt => "Trajectory-DT",
            Method::PureLearnedDt => "Pure-Learned-DT",
            Method::Dt => "DT",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.display_name())
    }
}

impl FromStr for Method {
    type Err = ModelError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.id() == s)
            .ok_or_else(|| ModelError::InvalidConfig {
                field: "method",
                value: format!("'{s}' (known: {})", Method::ALL.map(Method::id).join(", ")),
                reason: "not a method of the paper",
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_through_str_and_serde() {
        for m in Method::ALL {
            assert_eq!(m.id().parse::<Method>().unwrap(), m);
            assert_eq!(
                serde_json::to_string(&m).unwrap(),
                format!("\"{}\"", m.id())
            );
        }
        assert!("prompt-dt".parse::<Method>().is_err());
    }
}
