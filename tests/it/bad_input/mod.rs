//! Bad input, in one place: every invalid parameter, value and saved file gets a typed
//! error naming what was wrong (`typed_errors`), arbitrary and hostile input never makes
//! the library panic, loop or allocate without bound (`hostile_input`), and the
//! numerical edges stay exact (`robustness`).

mod hostile_input;
mod robustness;
mod typed_errors;
