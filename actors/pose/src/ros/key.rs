//! The Zenoh key expression rmw_zenoh publishes a topic's messages on:
//! `<domain_id>/<topic without its leading slash>/<type name>/<type hash>`, the type name
//! in DDS's mangled form (`nav_msgs::msg::dds_::Odometry_`) and the type hash
//! `RIHS01_<64 hex>` (ROS 2's type description hash, one per message definition, so it can
//! differ between distributions). `*` for the hash matches any one chunk: any
//! distribution's hash, and the placeholder of distributions that have none.

use std::fmt;

/// The mangled type name of `nav_msgs/msg/Odometry`.
pub const ODOMETRY_TYPE_NAME: &str = "nav_msgs::msg::dds_::Odometry_";

/// Why a topic or type hash cannot make a key expression.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyExprError {
    /// Not a ROS 2 topic name.
    #[error("topic `{0}` is not a ROS 2 topic name: `/`-separated words of letters, digits and `_`, none empty or starting with a digit (no `~` or `{{}}` substitutions)")]
    BadTopic(String),
    /// Neither `*` nor `RIHS01_` and 64 lowercase hex digits.
    #[error("type hash `{0}` is neither \"*\" nor RIHS01_ followed by 64 lowercase hex digits")]
    BadTypeHash(String),
}

/// Whether `topic` is a fully qualified ROS 2 topic name (the leading `/` optional).
pub fn valid_topic(topic: &str) -> bool {
    let t = topic.strip_prefix('/').unwrap_or(topic);
    !t.is_empty()
        && t.split('/').all(|w| {
            !w.is_empty()
                && !w.starts_with(|c: char| c.is_ascii_digit())
                && w.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        })
}

/// Whether `hash` is `*` or a RIHS01 hash.
pub fn valid_type_hash(hash: &str) -> bool {
    hash == "*"
        || hash
            .strip_prefix("RIHS01_")
            .is_some_and(|h| h.len() == 64 && h.chars().all(|c| c.is_ascii_digit() || ('a'..='f').contains(&c)))
}

/// The key expression of `topic`'s `nav_msgs/msg/Odometry` messages in `domain_id`.
pub fn odometry_key_expr(domain_id: u32, topic: &str, type_hash: &str) -> Result<String, KeyExprError> {
    if !valid_topic(topic) {
        return Err(KeyExprError::BadTopic(topic.to_owned()));
    }
    if !valid_type_hash(type_hash) {
        return Err(KeyExprError::BadTypeHash(type_hash.to_owned()));
    }
    Ok(Key { domain_id, topic: topic.strip_prefix('/').unwrap_or(topic), type_hash }.to_string())
}

struct Key<'a> {
    domain_id: u32,
    topic: &'a str,
    type_hash: &'a str,
}

impl fmt::Display for Key<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}/{ODOMETRY_TYPE_NAME}/{}", self.domain_id, self.topic, self.type_hash)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_is_rmw_zenohs() {
        assert_eq!(
            odometry_key_expr(0, "odometry/filtered", "*").unwrap(),
            "0/odometry/filtered/nav_msgs::msg::dds_::Odometry_/*"
        );
        let hash = format!("RIHS01_{}", "0123456789abcdef".repeat(4));
        assert_eq!(
            odometry_key_expr(42, "/robot1/odometry/filtered", &hash).unwrap(),
            format!("42/robot1/odometry/filtered/nav_msgs::msg::dds_::Odometry_/{hash}")
        );
    }

    #[test]
    fn bad_topics_and_hashes_are_refused() {
        for t in ["", "/", "a//b", "a/", "1odom", "odom/~", "odom*", "{ns}/odom", "odo m", "a/$*"] {
            assert_eq!(odometry_key_expr(0, t, "*"), Err(KeyExprError::BadTopic(t.into())), "{t}");
        }
        let short = format!("RIHS01_{}", "ab".repeat(31));
        let upper = format!("RIHS01_{}", "AB".repeat(32));
        for h in ["", "**", "RIHS01_", short.as_str(), upper.as_str(), "TypeHashNotSupported"] {
            assert_eq!(odometry_key_expr(0, "odom", h), Err(KeyExprError::BadTypeHash(h.into())), "{h}");
        }
    }
}
