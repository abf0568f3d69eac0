//! The crate's own `macro_rules!` for patterns that would otherwise be written many times
//! (declared first in the crate root, so every module sees them).

/// A type's saved form, checked on the way in (with the `serde` feature): the
/// deserialized struct `$repr`, and `TryFrom<$repr>` for the type, whose body runs the
/// checks (and usually the type's own constructor) with the fields of `$r`. The type
/// reads itself back through it with `#[serde(try_from = "...")]`.
macro_rules! saved_form {
    (
        $(#[$meta:meta])*
        struct $repr:ident {
            $($(#[$field_meta:meta])* $field:ident: $field_ty:ty),* $(,)?
        }
        => $ty:ty, |$r:ident| $body:block
    ) => {
        #[cfg(feature = "serde")]
        #[derive(serde::Deserialize)]
        $(#[$meta])*
        struct $repr {
            $($(#[$field_meta])* $field: $field_ty),*
        }

        #[cfg(feature = "serde")]
        impl TryFrom<$repr> for $ty {
            type Error = $crate::Error;
            fn try_from($r: $repr) -> $crate::Result<Self> $body
        }
    };
}
