//! End conditions of the rod (docs/numerics.md §12.4): which six of the end values (v, ω
//! or f, q) the boundary rows of the box scheme prescribe at s = 0 and s = L.

/// How one end of the rod is held.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EndCondition {
    /// Position and frame held (or moved) by a clamp: v and ω prescribed.
    #[default]
    Clamp,
    /// A ball joint: position held (or moved), no moment: v prescribed, q = 0.
    Pinned,
    /// No force and no moment: f = 0, q = 0.
    Free,
    /// A clamp free to slide along its own axis a3: v1, v2, ω prescribed, f3 = 0.
    Sliding,
}

impl EndCondition {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            EndCondition::Clamp => "clamp",
            EndCondition::Pinned => "pinned",
            EndCondition::Free => "free",
            EndCondition::Sliding => "sliding",
        }
    }

    /// Whether the end's frame is held (clamp, sliding): its moment is a reaction.
    pub fn holds_frame(self) -> bool {
        matches!(self, EndCondition::Clamp | EndCondition::Sliding)
    }

    /// Whether the end's position is held across its axis at least (all but free).
    pub fn holds_position(self) -> bool {
        self != EndCondition::Free
    }
}

impl std::str::FromStr for EndCondition {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "clamp" => Ok(EndCondition::Clamp),
            "pinned" => Ok(EndCondition::Pinned),
            "free" => Ok(EndCondition::Free),
            "sliding" => Ok(EndCondition::Sliding),
            other => Err(format!(
                "'{other}' is not one of clamp, pinned, free, sliding"
            )),
        }
    }
}

/// The end conditions of both ends.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ends {
    /// At s = 0 (the fixed clamp of the paper's scenes).
    pub fixed: EndCondition,
    /// At s = L (the moving clamp).
    pub moving: EndCondition,
}
