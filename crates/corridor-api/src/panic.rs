//! The message of a caught panic, for errors that report a callable's or a callback's panic.

use std::any::Any;

/// The message a panic carried: its payload when that is a `&str` or a `String` (what
/// `panic!` with a message produces), else `"non-string panic payload"`.
///
/// Pass the payload itself (`&*payload` for the `Box` that `catch_unwind` returns), not a
/// reference to the box: a `&Box<dyn Any>` is itself an `Any` and would never match.
pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "non-string panic payload".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::panic::catch_unwind;

    #[test]
    fn messages_of_str_string_and_other_payloads() {
        let p = catch_unwind(|| panic!("plain")).unwrap_err();
        assert_eq!(panic_message(&*p), "plain");
        let p = catch_unwind(|| panic!("formatted {}", 1)).unwrap_err();
        assert_eq!(panic_message(&*p), "formatted 1");
        let p = catch_unwind(|| std::panic::panic_any(7_u32)).unwrap_err();
        assert_eq!(panic_message(&*p), "non-string panic payload");
    }
}
