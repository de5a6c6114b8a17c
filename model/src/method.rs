//! The five methods compared in the paper, with their ids (run names, JSON keys) and display
//! names (table columns, plot legends), plus any registered prompt layout: the one registry of
//! methods that the prompt kinds, evaluation, tables and the command line read.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::ModelError;
use crate::prompt_layout::LayoutId;

/// A prompting scheme of the Decision Transformer (paper §4, Table 1), or a registered layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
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
    /// A prompt layout registered with [`crate::register_prompt_layout`].
    Layout(LayoutId),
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

    /// The paper's methods, then every registered layout: the tables' columns.
    pub fn all() -> Vec<Method> {
        Self::ALL
            .into_iter()
            .chain(LayoutId::all().into_iter().map(Method::Layout))
            .collect()
    }

    /// The id used in run directories and JSON: `task-learned-dt`, `task-dt`, ….
    pub fn id(self) -> &'static str {
        match self {
            Method::TaskLearnedDt => "task-learned-dt",
            Method::TaskDt => "task-dt",
            Method::TrajectoryDt => "trajectory-dt",
            Method::PureLearnedDt => "pure-learned-dt",
            Method::Dt => "dt",
            Method::Layout(layout) => layout.id(),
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
            Method::Layout(layout) => layout.layout().name,
        }
    }

    /// What the method's prompt is, in one line (`--help`).
    pub fn summary(self) -> &'static str {
        match self {
            Method::TaskLearnedDt => {
                "Task parameters plus a learned prompt: the full minimalist prompt (ours)"
            }
            Method::TaskDt => "Task parameters only (ours)",
            Method::TrajectoryDt => "An expert trajectory segment as prompt (Prompt-DT)",
            Method::PureLearnedDt => "A learned prompt only",
            Method::Dt => "No prompt",
            Method::Layout(layout) => layout.layout().summary,
        }
    }
}

impl Serialize for Method {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.id())
    }
}

impl<'de> Deserialize<'de> for Method {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let id = String::deserialize(d)?;
        id.parse().map_err(serde::de::Error::custom)
    }
}

/// `--method`'s values: the paper's methods (a layout registered at run time is not among
/// them; the library functions take it).
#[cfg(feature = "clap")]
impl clap::ValueEnum for Method {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.id()).help(self.summary()))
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
        let all = Method::all();
        all.iter()
            .copied()
            .find(|m| m.id() == s)
            .ok_or_else(|| ModelError::InvalidConfig {
                field: "method",
                value: format!(
                    "'{s}' (known: {})",
                    all.iter().map(|m| m.id()).collect::<Vec<_>>().join(", ")
                ),
                reason: "not a method of the paper nor a registered prompt layout",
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
