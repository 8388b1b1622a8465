//! Natural order of file names: runs of digits compare by their value, so `frame_2` comes before
//! `frame_10` (as file managers and most sequence tools order frames).

use std::cmp::Ordering;

/// Compares `a` and `b` naturally: digit runs by value (then by length, so `07` follows `7`), other
/// characters as they are.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut a, mut b) = (a.as_bytes(), b.as_bytes());
    loop {
        match (a.first(), b.first()) {
            (None, None) => return Ordering::Equal,
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(x), Some(y)) if x.is_ascii_digit() && y.is_ascii_digit() => {
                let run = |s: &[u8]| s.iter().take_while(|c| c.is_ascii_digit()).count();
                let (ra, rb) = (run(a), run(b));
                let (da, db) = (&a[..ra], &b[..rb]);
                // Compare values without overflow: strip leading zeros, then by length, then digits.
                let strip = |d: &[u8]| {
                    let z = d.iter().take_while(|&&c| c == b'0').count();
                    d.len() - z
                };
                let (va, vb) = (&da[ra - strip(da)..], &db[rb - strip(db)..]);
                let order = va
                    .len()
                    .cmp(&vb.len())
                    .then_with(|| va.cmp(vb))
                    .then_with(|| ra.cmp(&rb));
                if order != Ordering::Equal {
                    return order;
                }
                (a, b) = (&a[ra..], &b[rb..]);
            }
            (Some(x), Some(y)) => {
                if x != y {
                    return x.cmp(y);
                }
                (a, b) = (&a[1..], &b[1..]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digit_runs_compare_by_value() {
        let mut names = vec![
            "frame_10.exr",
            "frame_2.exr",
            "frame_1.exr",
            "frame_02.exr",
            "a",
            "frame_",
        ];
        names.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            names,
            [
                "a",
                "frame_",
                "frame_1.exr",
                "frame_2.exr",
                "frame_02.exr",
                "frame_10.exr"
            ]
        );
        // Longer than any integer type.
        assert_eq!(
            natural_cmp("x99999999999999999999999", "x100000000000000000000000"),
            Ordering::Less
        );
    }
}
