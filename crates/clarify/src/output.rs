//! JSON output helpers: one object on stdout, infinite numbers as the strings "inf"/"-inf".

use serde_json::Value;

/// A number as JSON, with ±∞ as the strings "inf"/"-inf" and NaN as "nan" (DESIGN §9).
pub fn num(x: f64) -> Value {
    if x == f64::INFINITY {
        Value::String("inf".into())
    } else if x == f64::NEG_INFINITY {
        Value::String("-inf".into())
    } else if x.is_nan() {
        Value::String("nan".into())
    } else {
        serde_json::Number::from_f64(x)
            .map(Value::Number)
            .unwrap_or(Value::Null)
    }
}

/// Prints one JSON object on stdout.
pub fn print_json(v: &Value) {
    println!("{v}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infinities_become_strings() {
        assert_eq!(num(f64::INFINITY), Value::String("inf".into()));
        assert_eq!(num(f64::NEG_INFINITY), Value::String("-inf".into()));
        assert_eq!(num(1.5), serde_json::json!(1.5));
    }
}
