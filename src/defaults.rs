//! The one serde default a plain `#[serde(default)]` cannot express on a
//! field of a struct that also has required fields (and so no `Default`)
//! or of an enum variant: `true`. Structs whose every field has a default
//! carry a container-level `#[serde(default)]` and one `impl Default`
//! instead.

/// `true`, for `#[serde(default = "crate::defaults::yes")]`.
pub(crate) fn yes() -> bool {
    true
}
