//! Shared by the xtask tests that run configs/paper.toml.

/// paper.toml's text without its mu design, for the tests that are not about it: its D-K
/// iteration is most of the preset's run time.
pub fn without_mu(text: &str) -> String {
    let start = text
        .find("[[controllers]]   # robust to the building itself")
        .expect("paper.toml has its mu design");
    let end = start + text[start..].find("\n\n").unwrap() + 2;
    let t = format!("{}{}", &text[..start], &text[end..]);
    t.replace(", \"mu-sync\"]", "]")
}
