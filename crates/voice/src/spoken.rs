//! Written ↔ spoken forms: what a person says for what the task parser reads, and back.
//!
//! People say "go to one point five, two" for "go to (1.5, 2)" and "follow the line to en five"
//! for "… to n5"; a recognizer hears words, the parser wants numbers and node names. [`spoken`]
//! turns typed text into the words one would say (the language model's corpus and the word
//! error rate's reference); [`written`] turns a transcript back into what the parser reads.

const ONES: [&str; 20] = [
    "zero",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "eleven",
    "twelve",
    "thirteen",
    "fourteen",
    "fifteen",
    "sixteen",
    "seventeen",
    "eighteen",
    "nineteen",
];
const TENS: [&str; 10] = ["", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety"];

/// An integer 0–999 in words ("twenty five"); larger ones digit by digit.
fn integer_words(digits: &str, out: &mut Vec<String>) {
    let Ok(n) = digits.parse::<u32>() else {
        digits.chars().filter_map(|c| c.to_digit(10)).for_each(|d| out.push(ONES[d as usize].into()));
        return;
    };
    if n >= 1000 || (digits.len() > 1 && digits.starts_with('0')) {
        digits.chars().filter_map(|c| c.to_digit(10)).for_each(|d| out.push(ONES[d as usize].into()));
        return;
    }
    let mut n = n;
    if n >= 100 {
        out.push(ONES[(n / 100) as usize].into());
        out.push("hundred".into());
        n %= 100;
        if n == 0 {
            return;
        }
    }
    if n < 20 {
        out.push(ONES[n as usize].into());
    } else {
        out.push(TENS[(n / 10) as usize].into());
        if n % 10 != 0 {
            out.push(ONES[(n % 10) as usize].into());
        }
    }
}

/// The words one says for `text`: lowercase, numbers in words ("1.5" → "one point five"),
/// node names spelled ("n5" → "n five"), punctuation dropped (apostrophes kept).
pub fn spoken(text: &str) -> String {
    let mut out: Vec<String> = Vec::new();
    let lower = text.to_lowercase();
    let mut token = String::new();
    let flush = |token: &mut String, out: &mut Vec<String>| {
        if token.is_empty() {
            return;
        }
        let t = std::mem::take(token);
        let t = t.trim_matches('\'');
        if t.is_empty() {
            return;
        }
        // A letter then digits: a node name ("n5") or a coordinate name ("x4").
        let split = t.find(|c: char| c.is_ascii_digit()).unwrap_or(t.len());
        let (head, tail) = t.split_at(split);
        if !head.is_empty() && !tail.is_empty() && tail.chars().all(|c| c.is_ascii_digit() || c == '.') {
            out.push(head.to_string());
            number_words(tail, out);
        } else if tail.chars().all(|c| c.is_ascii_digit() || c == '.') && !tail.is_empty() && head.is_empty() {
            number_words(tail, out);
        } else {
            out.push(t.to_string());
        }
    };
    let chars: Vec<char> = lower.chars().collect();
    for (k, &c) in chars.iter().enumerate() {
        let decimal_point =
            c == '.' && k > 0 && chars[k - 1].is_ascii_digit() && chars.get(k + 1).is_some_and(|n| n.is_ascii_digit());
        if c.is_ascii_alphanumeric() || c == '\'' || decimal_point {
            token.push(c);
        } else if c == '-' && chars.get(k + 1).is_some_and(|n| n.is_ascii_digit()) && token.is_empty() {
            out.push("minus".into());
        } else {
            flush(&mut token, &mut out);
        }
    }
    flush(&mut token, &mut out);
    out.join(" ")
}

fn number_words(number: &str, out: &mut Vec<String>) {
    match number.split_once('.') {
        Some((int, frac)) => {
            integer_words(if int.is_empty() { "0" } else { int }, out);
            out.push("point".into());
            frac.chars().filter_map(|c| c.to_digit(10)).for_each(|d| out.push(ONES[d as usize].into()));
        }
        None => integer_words(number, out),
    }
}

fn word_value(w: &str) -> Option<u32> {
    ONES.iter().position(|o| *o == w).map(|p| p as u32)
}

/// Reads a spoken number starting at `words[i]`: "twenty five", "one point five", "three
/// hundred and two"; returns its written form and the words it took.
fn read_number(words: &[&str], i: usize, max_frac: usize) -> Option<(String, usize)> {
    let mut j = i;
    let mut value: Option<u32> = None;
    let tens = |w: &str| TENS.iter().position(|t| !t.is_empty() && *t == w).map(|p| p as u32 * 10);
    if let Some(t) = words.get(j).and_then(|w| tens(w)) {
        value = Some(t);
        j += 1;
        if let Some(o) = words.get(j).and_then(|w| word_value(w)).filter(|o| (1..10).contains(o)) {
            value = Some(t + o);
            j += 1;
        }
    } else if let Some(o) = words.get(j).and_then(|w| word_value(w)) {
        value = Some(o);
        j += 1;
        if words.get(j) == Some(&"hundred") && (1..10).contains(&o) {
            let mut v = o * 100;
            j += 1;
            let k = if words.get(j) == Some(&"and") { j + 1 } else { j };
            if let Some((rest, used)) = read_number(words, k, 0).filter(|(r, _)| !r.contains('.')) {
                if let Ok(r) = rest.parse::<u32>() {
                    if r < 100 {
                        v += r;
                        j = k + used;
                    }
                }
            }
            value = Some(v);
        }
    }
    let v = value?;
    let mut text = v.to_string();
    if words.get(j) == Some(&"point") {
        let mut frac = String::new();
        let mut k = j + 1;
        // "one point five two point zero" is 1.5 then 2.0: a digit followed by "point" starts
        // the next number.
        while let Some(d) = words
            .get(k)
            .filter(|_| words.get(k + 1) != Some(&"point") && frac.len() < max_frac)
            .and_then(|w| word_value(w))
            .filter(|d| *d < 10)
        {
            frac.push(char::from_digit(d, 10).unwrap_or('0'));
            k += 1;
        }
        if !frac.is_empty() {
            text = format!("{v}.{frac}");
            j = k;
        }
    }
    Some((text, j - i))
}

/// What the parser reads for a transcript: numbers in digits, node names joined ("n five" →
/// "n5", also heard as "en five"), two numbers in a row after "to"/"at"/"towards" as a point
/// "(1.5, 2)".
pub fn written(transcript: &str) -> String {
    let words: Vec<&str> = transcript.split_whitespace().collect();
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    'words: while i < words.len() {
        let w = words[i];
        if (w == "n" || w == "en") && i + 1 < words.len() {
            if let Some((num, used)) = read_number(&words, i + 1, 0).filter(|(n, _)| !n.contains('.')) {
                out.push(format!("n{num}"));
                i += 1 + used;
                continue;
            }
        }
        if w == "minus" {
            if let Some((num, used)) = read_number(&words, i + 1, usize::MAX) {
                out.push(format!("-{num}"));
                i += 1 + used;
                continue;
            }
        }
        if let Some((first, used)) = read_number(&words, i, usize::MAX) {
            let after_to = out.last().is_some_and(|p| matches!(p.as_str(), "to" | "at" | "towards" | "toward"));
            if after_to {
                // A point: two numbers in a row. "one point five two" with nothing after is
                // (1.5, 2) here, not 1.52: coordinates are said to a decimal or two, in pairs.
                for frac in [usize::MAX, 1] {
                    let Some((x, used_x)) = read_number(&words, i, frac) else { continue };
                    let j = i + used_x;
                    let skip = usize::from(matches!(words.get(j), Some(&"comma") | Some(&"and")));
                    if let Some((y, used_y)) = read_number(&words, j + skip, usize::MAX) {
                        out.push(format!("({x}, {y})"));
                        i = j + skip + used_y;
                        continue 'words;
                    }
                }
            }
            out.push(first);
            i += used;
            continue;
        }
        out.push(w.to_string());
        i += 1;
    }
    out.join(" ")
}

/// Word error rate's parts: (substitutions + deletions + insertions, reference words), by
/// Levenshtein distance over words.
pub fn word_errors(reference: &str, hypothesis: &str) -> (usize, usize) {
    let r: Vec<&str> = reference.split_whitespace().collect();
    let h: Vec<&str> = hypothesis.split_whitespace().collect();
    let mut prev: Vec<usize> = (0..=h.len()).collect();
    let mut cur = vec![0; h.len() + 1];
    for i in 1..=r.len() {
        cur[0] = i;
        for j in 1..=h.len() {
            let sub = prev[j - 1] + usize::from(r[i - 1] != h[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    (prev[h.len()], r.len())
}
