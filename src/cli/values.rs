//! Parsers of option values shared by several subcommands: the image size `WxH` and positive
//! counts.

use std::str::FromStr;

/// Image size `WIDTHxHEIGHT` in pixels, e.g. `1280x720`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
}

/// The largest width or height accepted (px).
pub const MAX_IMAGE_SIDE: u32 = 16_384;

impl FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let usage = || format!("'{s}' is not WIDTHxHEIGHT in pixels (e.g. 1280x720)");
        let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(usage)?;
        let side = |v: &str| -> Result<u32, String> {
            let n: u32 = v.trim().parse().map_err(|_| usage())?;
            if n == 0 || n > MAX_IMAGE_SIDE {
                return Err(format!(
                    "'{s}': each side must be between 1 and {MAX_IMAGE_SIDE} pixels"
                ));
            }
            Ok(n)
        };
        Ok(Size {
            width: side(w)?,
            height: side(h)?,
        })
    }
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

/// A parser of positive counts (≥ 1), e.g. `--every`, `--samples`.
pub fn positive_count() -> clap::builder::RangedU64ValueParser<usize> {
    clap::builder::RangedU64ValueParser::<usize>::new().range(1..)
}
