//! Channels: what a topic carries and how much it matters.

/// How a channel behaves under load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChannelKind {
    /// A core's input (or output) that replay needs: never dropped by the recorder. Lost
    /// only when the live queue overflows, which marks the file as not replayable.
    CoreInput,
    /// A view for people: dropped first under load (counted), and no longer written while the
    /// disk quota cannot be met.
    View,
}

/// A schema as MCAP records it.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Schema {
    /// Its name (Foxglove recognises `foxglove.*` names).
    pub name: String,
    /// How `data` is written (`jsonschema`, or a name of ours).
    pub encoding: String,
    /// The schema itself.
    pub data: Vec<u8>,
}

/// One channel of a recording.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ChannelSpec {
    /// The topic, e.g. `/ugv/pose`.
    pub topic: String,
    /// Core input or view.
    pub kind: ChannelKind,
    /// How each message is encoded (`json`, or [`crate::codec::MESSAGE_ENCODING`]).
    pub message_encoding: String,
    /// Its schema (none for schemaless JSON).
    pub schema: Option<Schema>,
    /// Whether its latest message is written again at the start of every later file, so
    /// that each rotated file holds it (a setup every file needs to replay on its own).
    pub latched: bool,
}

impl ChannelSpec {
    /// A core-input channel of postcard-encoded Rust values of type `type_name`
    /// ([`crate::codec`]).
    pub fn core_input(topic: impl Into<String>, type_name: &str) -> Self {
        Self {
            topic: topic.into(),
            kind: ChannelKind::CoreInput,
            message_encoding: crate::codec::MESSAGE_ENCODING.to_owned(),
            schema: Some(crate::codec::schema(type_name)),
            latched: false,
        }
    }

    /// The same channel, latched: its latest message starts every later file too.
    pub fn latched(mut self) -> Self {
        self.latched = true;
        self
    }

    /// A view channel of JSON messages under a JSON schema (Foxglove opens these with no
    /// set-up).
    pub fn json_view(topic: impl Into<String>, schema_name: &str, json_schema: &str) -> Self {
        Self {
            topic: topic.into(),
            kind: ChannelKind::View,
            message_encoding: "json".to_owned(),
            schema: Some(Schema {
                name: schema_name.to_owned(),
                encoding: "jsonschema".to_owned(),
                data: json_schema.as_bytes().to_vec(),
            }),
            latched: false,
        }
    }
}

/// A registered channel: its index in the recorder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChannelId(pub(crate) usize);
