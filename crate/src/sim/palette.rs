//! The suite's colours: the training palette every demonstration draws its distractors from, and a
//! held-out palette of other colours for the paper's generalization test (distractors in colours no
//! demonstration shows). The two are twins index by index, so a scene drawn with either palette from
//! the same seed has the same layout and differs only in its distractors' colours.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// RLBench-like colours by name: the training palette.
pub const COLOURS: [(&str, [f64; 3]); 10] = [
    ("red", [0.9, 0.05, 0.05]),
    ("green", [0.1, 0.7, 0.15]),
    ("blue", [0.1, 0.2, 0.9]),
    ("yellow", [0.95, 0.85, 0.1]),
    ("cyan", [0.1, 0.8, 0.85]),
    ("magenta", [0.85, 0.1, 0.8]),
    ("orange", [0.95, 0.5, 0.05]),
    ("teal", [0.0, 0.45, 0.45]),
    ("white", [0.95, 0.95, 0.95]),
    ("purple", [0.5, 0.15, 0.7]),
];

/// The held-out palette, twin by twin with [`COLOURS`]: no demonstration shows these, and none is
/// close to a task's fixed colours (the red block, the green target, the blue block) or to the
/// table's wood.
pub const UNSEEN_COLOURS: [(&str, [f64; 3]); 10] = [
    ("black", [0.06, 0.06, 0.06]),
    ("pink", [0.98, 0.6, 0.8]),
    ("brown", [0.4, 0.22, 0.08]),
    ("lavender", [0.75, 0.7, 0.98]),
    ("olive", [0.42, 0.45, 0.05]),
    ("silver", [0.7, 0.72, 0.75]),
    ("peach", [1.0, 0.82, 0.65]),
    ("mauve", [0.6, 0.4, 0.5]),
    ("slate", [0.3, 0.35, 0.42]),
    ("charcoal", [0.22, 0.2, 0.2]),
];

/// Which palette a scene's drawn colours come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Palette {
    /// The colours of every demonstration ([`COLOURS`]).
    #[default]
    Training,
    /// Their held-out twins ([`UNSEEN_COLOURS`]), for evaluation only.
    Unseen,
}

impl Palette {
    /// The palette called `name` (`training` or `unseen`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "training" => Some(Self::Training),
            "unseen" => Some(Self::Unseen),
            _ => None,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Training => "training",
            Self::Unseen => "unseen",
        }
    }

    /// The distractor colour this palette puts where the training palette has `training` (a name
    /// of [`COLOURS`]): the same name, or its held-out twin. Tasks draw their distractors' colours
    /// with [`other_colours`] and paint them through this, so the random draws, and with them the
    /// scene's layout, are the same with either palette.
    pub fn paint(self, training: &'static str) -> &'static str {
        match (self, COLOURS.iter().position(|(n, _)| *n == training)) {
            (Self::Unseen, Some(i)) => UNSEEN_COLOURS[i].0,
            _ => training,
        }
    }
}

/// The colour called `name`, from either palette (grey for an unknown name).
pub fn colour(name: &str) -> [f64; 3] {
    COLOURS
        .iter()
        .chain(&UNSEEN_COLOURS)
        .find(|(n, _)| *n == name)
        .map(|(_, c)| *c)
        .unwrap_or([0.5; 3])
}

/// `n` training colours other than `except`, drawn without repeats.
pub fn other_colours(rng: &mut ChaCha8Rng, except: &str, n: usize) -> Vec<&'static str> {
    let mut pool: Vec<&str> = COLOURS.iter().map(|(n, _)| *n).filter(|c| *c != except).collect();
    (0..n.min(pool.len())).map(|_| pool.remove(rng.random_range(0..pool.len()))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_training_colour_has_its_own_unseen_twin() {
        let twins: Vec<&str> = COLOURS.iter().map(|(n, _)| Palette::Unseen.paint(n)).collect();
        for (i, t) in twins.iter().enumerate() {
            assert_eq!(*t, UNSEEN_COLOURS[i].0);
            assert_ne!(colour(t), [0.5; 3]);
            assert!(!twins[..i].contains(t));
            assert_eq!(Palette::Training.paint(COLOURS[i].0), COLOURS[i].0);
        }
    }

    #[test]
    fn no_unseen_colour_is_near_a_training_colour() {
        for (u, a) in UNSEEN_COLOURS {
            for (s, b) in COLOURS {
                let d = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
                assert!(d > 0.2, "{u} is {d:.2} from {s}");
            }
        }
    }
}
