//! The words the command language knows: verbs, colours, object types, sizes, selectors,
//! fixtures, filler, number words. Everything is lowercase ASCII; the tokenizer lowercases input.

use ferrobot_core::suggest::closest;

/// The verbs for "I can: …", in the order people usually learn them.
pub(crate) const VOCABULARY: [&str; 11] =
    ["pick up", "put", "bring", "go", "find", "sort", "follow the line", "stop", "wait", "come back", "charge"];

/// First words of every verb phrase the grammar accepts (a clause must start with one of them).
#[rustfmt::skip]
pub(crate) const VERB_WORDS: &[&str] = &[
    "pick", "grab", "grasp", "take", "lift", "get", "collect", "seize",
    "put", "place", "drop", "set", "deposit", "leave", "dump", "toss", "throw", "stash", "move", "carry", "transport",
    "shift",
    "bring", "fetch", "deliver", "hand", "give", "pass", "retrieve",
    "go", "drive", "navigate", "head", "travel", "proceed", "walk", "roll", "ride", "visit", "reach", "approach", "come",
    "return",
    "find", "locate", "seek", "spot", "detect", "search", "look", "scan", "where", "wheres",
    "sort", "organize", "organise", "tidy", "arrange", "clean", "declutter",
    "follow", "line",
    "stop", "halt", "freeze", "abort", "cancel", "emergency",
    "wait", "pause", "hold", "sleep", "stay", "rest",
    "charge", "recharge", "dock",
    "help",
];

/// Colour words; the simulator's twelve named colours plus `pink`. `gray` is spelled `grey`.
pub(crate) const COLOURS: &[&str] = &[
    "red", "green", "blue", "yellow", "orange", "purple", "cyan", "magenta", "black", "white", "grey", "brown", "pink",
];

/// A colour word in its canonical spelling.
pub(crate) fn colour(word: &str) -> Option<&'static str> {
    match word {
        "gray" => Some("grey"),
        "violet" => Some("purple"),
        _ => COLOURS.iter().find(|c| **c == word).copied(),
    }
}

/// Object types: (singular, plural). The singular is what a `TaskSpec` carries.
pub(crate) const KINDS: &[(&str, &str)] = &[
    ("ball", "balls"),
    ("box", "boxes"),
    ("cube", "cubes"),
    ("book", "books"),
    ("dumbbell", "dumbbells"),
    ("can", "cans"),
    ("block", "blocks"),
    ("bottle", "bottles"),
    ("cup", "cups"),
    ("mug", "mugs"),
    ("cylinder", "cylinders"),
    ("toy", "toys"),
    ("pen", "pens"),
    ("apple", "apples"),
    ("bag", "bags"),
    ("package", "packages"),
    ("parcel", "parcels"),
    ("brick", "bricks"),
    ("sphere", "spheres"),
    ("puck", "pucks"),
    ("tool", "tools"),
    ("shoe", "shoes"),
    ("plate", "plates"),
    ("bowl", "bowls"),
    ("marker", "markers"),
    ("tin", "tins"),
    ("jar", "jars"),
    ("disc", "discs"),
    ("cone", "cones"),
    ("ring", "rings"),
    ("weight", "weights"),
    ("crate", "crates"),
];

/// A type word: its singular and whether it was plural. Common misspellings map to the word.
pub(crate) fn kind(word: &str) -> Option<(&'static str, bool)> {
    let word = match word {
        "dumbell" => "dumbbell",
        "dumbells" => "dumbbells",
        "disk" => "disc",
        "disks" => "discs",
        other => other,
    };
    KINDS.iter().find_map(|(s, p)| {
        if *s == word {
            Some((*s, false))
        } else if *p == word {
            Some((*s, true))
        } else {
            None
        }
    })
}

/// Words that mean "any type of object": (word, plural).
pub(crate) fn generic_noun(word: &str) -> Option<bool> {
    match word {
        "object" | "thing" | "item" | "one" => Some(false),
        "objects" | "things" | "items" | "ones" | "stuff" | "toys_and_things" => Some(true),
        _ => None,
    }
}

/// Type words that are the same kind of thing for matching ("the green block" is a cube).
pub(crate) const KIND_SYNONYMS: &[&[&str]] = &[
    &["cube", "block", "brick"],
    &["box", "package", "parcel", "crate"],
    &["cup", "mug"],
    &["can", "tin"],
    &["ball", "sphere"],
    &["dumbbell", "weight"],
    &["disc", "puck"],
];

/// Whether two type words name the same kind of thing.
pub(crate) fn same_kind(a: &str, b: &str) -> bool {
    a == b || KIND_SYNONYMS.iter().any(|group| group.contains(&a) && group.contains(&b))
}

/// Words for drop zones.
pub(crate) fn is_bin_word(word: &str) -> bool {
    matches!(
        word,
        "bin" | "bins" | "basket" | "baskets" | "bucket" | "buckets" | "container" | "containers" | "tray" | "trays"
    )
}

/// Why a built-in fixture cannot be moved, for "I can't lift the wall: it is part of the building".
pub(crate) fn fixture_reason(word: &str) -> Option<&'static str> {
    match word {
        "wall" | "walls" | "floor" | "ceiling" | "door" | "doors" | "window" | "windows" | "room" | "building"
        | "house" | "stairs" | "pillar" | "column" | "corridor" | "hallway" | "ground" | "obstacle" | "obstacles" => {
            Some("it is part of the building")
        }
        "table" | "tables" | "shelf" | "shelves" | "desk" | "chair" | "sofa" | "couch" | "bed" | "cabinet"
        | "counter" | "bench" | "cupboard" | "fridge" | "wardrobe" => Some("it is furniture, fixed in place"),
        "dock" | "charger" | "station" => Some("the dock is fixed to the floor"),
        "line" | "lines" | "track" | "tape" => Some("it is painted on the floor"),
        "yourself" | "robot" | "myself" => Some("I can't lift myself"),
        "me" | "person" | "human" | "man" | "woman" | "people" => Some("I only handle objects, never people"),
        _ => None,
    }
}

/// Size words.
pub(crate) fn size(word: &str) -> Option<crate::spec::Size> {
    use crate::spec::Size;
    match word {
        "small" | "little" | "tiny" | "smaller" | "smallest" | "mini" => Some(Size::Small),
        "big" | "large" | "huge" | "bigger" | "biggest" | "larger" | "largest" | "giant" => Some(Size::Large),
        _ => None,
    }
}

/// Words dropped anywhere: politeness, adverbs that do not change the task.
pub(crate) fn is_filler(word: &str) -> bool {
    matches!(
        word,
        "please"
            | "pls"
            | "plz"
            | "kindly"
            | "now"
            | "just"
            | "thanks"
            | "thankyou"
            | "ok"
            | "okay"
            | "hey"
            | "hi"
            | "hello"
            | "quickly"
            | "slowly"
            | "carefully"
            | "gently"
            | "immediately"
            | "asap"
            | "actually"
            | "um"
            | "uh"
            | "robot"
            | "buddy"
            | "again"
            | "also"
            | "possibly"
            | "maybe"
            | "perhaps"
            | "really"
            | "simply"
            | "quick"
    )
}

/// Number words for durations and counts.
pub(crate) fn number_word(word: &str) -> Option<f64> {
    let n = match word {
        "zero" => 0.0,
        "one" | "a" | "an" => 1.0,
        "two" | "couple" => 2.0,
        "three" | "few" => 3.0,
        "four" => 4.0,
        "five" => 5.0,
        "six" => 6.0,
        "seven" => 7.0,
        "eight" => 8.0,
        "nine" => 9.0,
        "ten" => 10.0,
        "eleven" => 11.0,
        "twelve" => 12.0,
        "thirteen" => 13.0,
        "fourteen" => 14.0,
        "fifteen" => 15.0,
        "sixteen" => 16.0,
        "seventeen" => 17.0,
        "eighteen" => 18.0,
        "nineteen" => 19.0,
        "twenty" => 20.0,
        "thirty" => 30.0,
        "forty" => 40.0,
        "fifty" => 50.0,
        "sixty" => 60.0,
        "ninety" => 90.0,
        "hundred" => 100.0,
        "half" => 0.5,
        _ => return None,
    };
    Some(n)
}

/// Time units, in seconds.
pub(crate) fn time_unit(word: &str) -> Option<f64> {
    match word {
        "s" | "sec" | "secs" | "second" | "seconds" | "moment" | "moments" => Some(1.0),
        "ms" | "millisecond" | "milliseconds" => Some(0.001),
        "min" | "mins" | "minute" | "minutes" => Some(60.0),
        "h" | "hr" | "hour" | "hours" => Some(3600.0),
        "bit" => Some(2.0),
        _ => None,
    }
}

/// Length units; the world frame is in metres.
pub(crate) fn length_unit(word: &str) -> Option<f64> {
    match word {
        "m" | "meter" | "meters" | "metre" | "metres" => Some(1.0),
        "cm" | "centimeters" | "centimetres" => Some(0.01),
        _ => None,
    }
}

/// Grammar words that are neither content nor filler: articles, prepositions, conjunctions,
/// pronouns and the parts of multi-word phrases.
#[rustfmt::skip]
const FUNCTION_WORDS: &[&str] = &[
    "help", "what", "do", "through", "the", "a", "an", "any", "some", "all", "every", "each", "both", "of", "to",
    "into", "in", "inside", "on", "onto", "at", "toward", "towards", "over", "up", "down", "off", "away", "back",
    "near", "next", "beside", "by", "close", "from", "and", "then", "after", "that", "this", "these", "those", "it",
    "its", "them", "they", "their", "there", "here", "me", "us", "my", "your", "yourself", "home", "base", "start",
    "starting", "point", "position", "location", "coordinates", "coordinate", "x", "y", "node", "for", "you", "could",
    "can", "would", "will", "should", "must", "need", "want", "like", "i", "id", "lets", "let", "go", "ahead", "try",
    "first", "finally", "afterwards", "afterward", "where", "belongs", "belong", "goes", "matching", "right", "left",
    "correct", "proper", "same", "own", "nearest", "closest", "farthest", "furthest", "leftmost", "rightmost", "most",
    "everything", "anything", "around", "until", "till", "moving", "motion", "still", "put", "is", "are", "colour",
    "color", "colours", "colors", "place", "spot", "area", "mess", "line", "lines", "track", "tape", "path", "yellow",
    "charging", "station", "pad", "battery", "emergency", "as", "far", "reaching", "reach", "once", "done", "with",
    "which", "one", "ones", "please", "thank", "thanks", "than", "be", "being", "single", "rest", "other", "others",
    "more", "started", "am", "we", "forward", "forwards", "backward", "backwards", "side", "'s",
];

/// The grammar's small words a misspelling may stand for ("teh" → "the"), after the content words.
pub(crate) fn correction_words() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = vec![
        "the",
        "to",
        "in",
        "into",
        "on",
        "up",
        "and",
        "then",
        "bin",
        "bins",
        "object",
        "objects",
        "thing",
        "things",
        "everything",
        "line",
        "home",
        "seconds",
        "nearest",
        "closest",
        "farthest",
        "please",
        "next",
        "near",
        "room",
        "start",
        "back",
        "here",
        "there",
        "all",
        "every",
        "with",
        "from",
        "for",
        "me",
        "you",
        "it",
        "them",
    ];
    v.extend(FUNCTION_WORDS.iter().copied().filter(|w| w.len() > 2));
    v
}

/// Everyday words of chatter around a request ("so", "hope you're well", "if you don't mind",
/// "cheers"): known English, so never taken for a misspelt command word, and carrying no
/// content of their own.
#[rustfmt::skip]
const CHATTER: &[&str] = &[
    "so", "oh", "um", "umm", "uh", "hmm", "ugh", "well", "yeah", "yes", "no", "sorry", "cheers", "good", "morning",
    "evening", "afternoon", "night", "favour", "favor", "star", "pal", "mate", "friend", "chance", "free", "whenever",
    "when", "if", "why", "how", "bother", "trouble", "mind", "wondering", "wonder", "hope", "doing", "lot", "later",
    "forever", "much", "appreciated", "appreciate", "busy", "kind", "got", "check", "something", "wandering", "great",
    "nice", "lovely", "awesome", "love", "possible", "doable", "rush", "hurry", "job", "new", "task", "last", "thing",
    "today", "promise", "best", "think", "guess", "bunch", "ton", "lying", "sitting", "around", "mess",
    "whole", "bit", "out", "trying", "meaning", "ask", "anywhere", "see", "okay", "alright",
    "wanted", "been", "was", "were", "did", "does", "has", "had", "advance", "real", "quite", "very", "too",
    "before", "entire", "neat",
];

/// Every word the lexicon lists — verbs, colours, object kinds and their plurals, drop zones,
/// sizes, function words, chatter, places, numbers and units — for a speech recognizer's
/// vocabulary (`ferrobot-voice` builds its language model over these). Sorted, no repeats.
pub(crate) fn all_words() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = VERB_WORDS
        .iter()
        .chain(COLOURS)
        .chain(FUNCTION_WORDS)
        .chain(CHATTER)
        .copied()
        .chain(KINDS.iter().flat_map(|(s, p)| [*s, *p]))
        .chain(["bin", "bins", "basket", "bucket", "container", "tray", "object", "objects", "thing", "things"])
        .chain(["item", "items", "small", "little", "big", "large", "smallest", "biggest", "largest", "kitchen"])
        .chain(["dock", "shelf", "door", "wall", "table", "pillar", "floor", "charger", "seconds", "second"])
        .chain(["minute", "minutes", "meter", "meters", "metre", "metres", "hundred", "twenty", "thirty"])
        .chain(["forty", "fifty", "zero", "two", "three", "four", "five", "six", "seven", "eight", "nine"])
        .chain(["ten", "half", "now", "just", "quickly", "slowly", "carefully", "gently", "robot", "again"])
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Whether `word` is known to the language at all (so it is not reported as unknown).
pub(crate) fn is_known(word: &str) -> bool {
    CHATTER.contains(&word) || is_grammar_word(word) || is_verb_s_form(word)
}

/// "looks", "goes", "finds": a verb's third-person form, said about something rather than
/// asked for ("your battery looks low") — known English, never a misspelling.
fn is_verb_s_form(word: &str) -> bool {
    word.len() > 3
        && (word.strip_suffix("es").is_some_and(|b| VERB_WORDS.contains(&b))
            || word.strip_suffix('s').is_some_and(|b| VERB_WORDS.contains(&b)))
}

fn is_grammar_word(word: &str) -> bool {
    VERB_WORDS.contains(&word)
        || colour(word).is_some()
        || kind(word).is_some()
        || generic_noun(word).is_some()
        || is_bin_word(word)
        || fixture_reason(word).is_some()
        || size(word).is_some()
        || is_filler(word)
        || number_word(word).is_some()
        || time_unit(word).is_some()
        || length_unit(word).is_some()
        || FUNCTION_WORDS.contains(&word)
        || matches!(word, "dock" | "charger" | "shelf" | "shelves" | "point" | "look" | "search")
}

/// The known word closest to `word` by [`edit_distance`](ferrobot_core::suggest::edit_distance), when it is close
/// enough to be a typo: 1 edit for words up to 4 letters, 2 for longer ones. Content words
/// (verbs first) win ties, so "pik" suggests "pick", not "pink".
pub(crate) fn nearest_known(word: &str) -> Option<&'static str> {
    let limit = if word.chars().count() <= 4 { 1 } else { 2 };
    let candidates = VERB_WORDS
        .iter()
        .copied()
        .chain(COLOURS.iter().copied())
        .chain(KINDS.iter().flat_map(|(s, p)| [*s, *p]))
        .chain(["object", "objects", "thing", "things", "everything", "bin", "bins", "up", "line", "home"])
        .chain(["seconds", "nearest", "closest", "farthest", "leftmost", "rightmost", "small", "big", "large"]);
    closest(word, candidates, limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typos_suggest_verbs_first() {
        assert_eq!(nearest_known("pik"), Some("pick"));
        assert_eq!(nearest_known("grabb"), Some("grab"));
        assert_eq!(nearest_known("frobnicate"), None);
    }
}
