//! Prompt layouts: a prompt of task and learned tokens given by its token list, so that a new
//! prompting method is one layout and one registry call ([`register_prompt_layout`]). The
//! built-in Task-DT, Task-Learned-DT and Pure-Learned-DT are such lists too
//! ([`crate::prompt_tokens`]); the forward and backward passes read every list the same way,
//! so a layout needs no code of its own in the model.

use std::fmt;

use registry::{Entry, Registry};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{ModelError, Result};
use crate::method::Method;
use crate::prompt::PromptToken;

/// A prompting method defined by its token list: which tokens precede the K-step context.
#[derive(Clone, Copy, Debug)]
pub struct PromptLayout {
    /// The method id (run names, JSON keys, `--method`), e.g. `single-task-learned-dt`.
    pub id: &'static str,
    /// The name in tables and legends, e.g. `Single-Task-Learned-DT`.
    pub name: &'static str,
    /// One line on what the prompt is (`--help`).
    pub summary: &'static str,
    /// The token list for `n` learned tokens per type (R, s, a). It may use the task
    /// parameter c ([`PromptToken::Task`]) any number of times and each learned token
    /// `Z { kind < 3, i < n }` at most once.
    pub tokens: fn(n: usize) -> Vec<PromptToken>,
}

impl Entry for PromptLayout {
    fn id(&self) -> &'static str {
        self.id
    }
}

/// The registered layouts (none is built in: the paper's methods are [`Method`]'s own).
static LAYOUTS: Registry<PromptLayout> = Registry::new(&[]);

/// The layout's list for `n` learned tokens per type, checked: not empty, learned tokens in
/// range and unique.
fn checked_tokens(layout: &PromptLayout, n: usize) -> Result<Vec<PromptToken>> {
    let list = (layout.tokens)(n);
    let bad = |reason| ModelError::InvalidConfig {
        field: "prompt layout",
        value: format!("'{}' with {n} learned tokens per type: {list:?}", layout.id),
        reason,
    };
    if list.is_empty() {
        return Err(bad("a layout needs at least one token"));
    }
    let mut seen = Vec::new();
    for tok in &list {
        if let PromptToken::Z { kind, i } = *tok {
            if kind >= 3 || i >= n {
                return Err(bad("learned tokens are Z { kind < 3, i < n }"));
            }
            if seen.contains(&(kind, i)) {
                return Err(bad("a learned token may appear once"));
            }
            seen.push((kind, i));
        }
    }
    Ok(list)
}

/// Registers `layout` as a method: from here on `Method::from_str`, checkpoints and the study
/// know it. An id taken by a paper method or another layout, or a layout whose list is not
/// valid for 1 and 5 learned tokens per type, is refused.
pub fn register_prompt_layout(layout: PromptLayout) -> Result<Method> {
    if Method::ALL.iter().any(|m| m.id() == layout.id) {
        return Err(ModelError::InvalidConfig {
            field: "prompt layout",
            value: format!("'{}'", layout.id),
            reason: "is the id of one of the paper's methods",
        });
    }
    for n in [1, 5] {
        checked_tokens(&layout, n)?;
    }
    LAYOUTS
        .register(layout)
        .map_err(|message| ModelError::Registry { message })?;
    Ok(Method::Layout(LayoutId(layout)))
}

/// A registered layout, as [`Method`] and [`crate::PromptKind`] hold it: `Copy`, compared and
/// written by its id (unique in the registry), and read back only if the layout is registered
/// in the reading process. It carries the layout, so using it never looks the registry up.
#[derive(Clone, Copy, Debug)]
pub struct LayoutId(PromptLayout);

impl LayoutId {
    /// The registered layout with this id.
    pub fn find(id: &str) -> Option<Self> {
        LAYOUTS.find(id).map(Self)
    }

    /// Every registered layout, in registration order.
    pub fn all() -> Vec<Self> {
        LAYOUTS.ids().into_iter().filter_map(Self::find).collect()
    }

    /// The layout's id.
    pub fn id(self) -> &'static str {
        self.0.id
    }

    /// The layout itself.
    pub fn layout(self) -> PromptLayout {
        self.0
    }

    /// Its token list for `n` learned tokens per type, checked.
    pub fn tokens(self, n: usize) -> Result<Vec<PromptToken>> {
        checked_tokens(&self.0, n)
    }
}

impl PartialEq for LayoutId {
    fn eq(&self, other: &Self) -> bool {
        self.id() == other.id()
    }
}

impl Eq for LayoutId {}

impl PartialOrd for LayoutId {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for LayoutId {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.id().cmp(other.id())
    }
}

impl std::hash::Hash for LayoutId {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.id().hash(state);
    }
}

impl fmt::Display for LayoutId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.id())
    }
}

impl Serialize for LayoutId {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.id())
    }
}

impl<'de> Deserialize<'de> for LayoutId {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let id = String::deserialize(d)?;
        Self::find(&id).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "prompt layout '{id}' is not registered in this program (register it with \
                 model::register_prompt_layout before reading its runs)"
            ))
        })
    }
}
