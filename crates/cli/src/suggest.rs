//! "Unknown X; known: …; did you mean …?" for names the user types (algorithms, envs, shapes).

/// The one sentence for an unknown `name` of `kind`: the known names, and the closest one when
/// it is a plausible typo (at most a third of its letters wrong).
use ferrobot_core::suggest::edit_distance;
pub fn unknown(kind: &str, name: &str, known: &[&str]) -> String {
    let mut message = format!("unknown {kind} `{name}`; known: {}", known.join(", "));
    if let Some(close) = closest(name, known) {
        message.push_str(&format!("; did you mean `{close}`?"));
    }
    message
}

/// The known name nearest to `name` by case-insensitive edit distance, if it is close enough.
pub fn closest<'a>(name: &str, known: &[&'a str]) -> Option<&'a str> {
    let name = name.to_lowercase();
    known
        .iter()
        .map(|k| (edit_distance(&name, &k.to_lowercase()), *k))
        .filter(|(d, k)| *d > 0 && *d <= k.chars().count().div_ceil(3))
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_only_plausible_typos() {
        let envs = ["gridworld", "CartPole-v1", "Pendulum-v1"];
        assert_eq!(closest("CartPole-v9", &envs), Some("CartPole-v1"));
        assert_eq!(closest("cartpole-v1", &envs), None, "same name in another case is distance 0");
        assert_eq!(closest("bogus", &envs), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
