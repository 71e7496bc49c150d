//! The compact row encoding of MCAP traces: CDR messages with a `ros2msg` schema per table (one
//! recorder: a program, or the world of a match), which Foxglove, Lichtblick, PlotJuggler and the
//! MCAP libraries' ROS 2 support decode natively.
//!
//! One message per base tick at which any layer of the table stepped:
//!
//! ```text
//! uint64 tick                 # the base tick
//! uint64[k] stepped           # bit l % 64 of word l / 64: layer l stepped at this tick
//! nbh_trace/Servo left_leg_knee_servo     # one field per layer (a table of one layer has
//! ...                                     #   its columns here directly)
//! ================================================================================
//! MSG: nbh_trace/Servo
//! float64 follow              # Follow (activation)
//! ...
//! ```
//!
//! A layer that did not step holds its previous row (NaN before its first step), so every field
//! of every message is the layer's current value (Foxglove plots it as steps); `stepped` says
//! which rows are new, and readers rebuild exactly the recorded rows from it. Layers with the same
//! fields share one message type.
//!
//! Encoding: XCDR1 little endian: the 4-byte encapsulation header `00 01 00 00`, then the tick,
//! the `stepped` words and every value as 8 little-endian bytes (all fields are 8 bytes wide, so
//! none needs padding): `4 + 8 · (1 + k + columns)` bytes, every f64 bit pattern kept.
//!
//! Topic: `/behavior/<path>` of a one-layer table; otherwise `/behavior/<prefix>` with the path
//! segments all its layers share (but each layer keeps at least its last one), or the program's
//! name when they share none; a layer's field is the rest of its path (`player/soccer` →
//! `player_soccer`).
//!
//! Names: ROS 2 field names must match `^[a-z](_?[a-z0-9]+)*$` (Foxglove's parser and `rosidl`:
//! lower case, no leading, trailing or double `_`), so [`field_name`] maps each name to one:
//! `KickBall` → `kick_ball`, `desired.KickBall` → `desired_kick_ball`, `gait.x` → `gait_x`,
//! `IMUPitch` → `imu_pitch`; other characters become `_`, a name that would start with a digit
//! gets `c_` in front, an empty one is `c`, and a name taken already (or `tick`, `stepped`) gets
//! `_2`, `_3`, ... appended. Type names (`^[A-Z][A-Za-z0-9]*$`) are the camel-cased path. The
//! mapping is deterministic; the original names travel in the channel metadata (`nbh.layers`),
//! so readers recover them exactly.
//!
//! Guarantees: [`decode`] reads exactly what [`TickMessage`] encodes; it checks the header and the length
//! and never panics.

use std::collections::{BTreeMap, BTreeSet};

/// XCDR1, little endian (`CDR_LE`), no options.
pub(super) const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// The ROS 2 field name of a column (before making it unique, see the module docs).
pub(super) fn field_name(name: &str) -> String {
    let chars: Vec<char> = name.chars().collect();
    let mut out = String::with_capacity(name.len() + 4);
    for (i, &c) in chars.iter().enumerate() {
        if c.is_ascii_uppercase() {
            let prev = i.checked_sub(1).map(|p| chars[p]);
            let next = chars.get(i + 1);
            // A word starts at an upper-case letter after a lower-case letter or digit
            // (`KickBall`), or at the last capital of an acronym before a lower-case letter
            // (`IMUPitch`).
            let after_word = prev.is_some_and(|p| p.is_ascii_lowercase() || p.is_ascii_digit());
            let ends_acronym =
                prev.is_some_and(|p| p.is_ascii_uppercase()) && next.is_some_and(char::is_ascii_lowercase);
            if after_word || ends_acronym {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else if c.is_ascii_lowercase() || c.is_ascii_digit() {
            out.push(c);
        } else {
            out.push('_');
        }
    }
    let mut name = out.split('_').filter(|s| !s.is_empty()).collect::<Vec<_>>().join("_");
    if name.is_empty() {
        name.push('c');
    } else if name.starts_with(|c: char| c.is_ascii_digit()) {
        name.insert_str(0, "c_");
    }
    name
}

/// ROS 2 field names for `names`, unique and never `tick` or `stepped`.
pub(super) fn field_names<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut taken = BTreeSet::from(["tick".to_owned(), "stepped".to_owned()]);
    names
        .into_iter()
        .map(|column| {
            let base = field_name(column);
            let mut name = base.clone();
            let mut n = 2;
            while taken.contains(&name) {
                name = format!("{base}_{n}");
                n += 1;
            }
            taken.insert(name.clone());
            name
        })
        .collect()
}

/// A ROS 2 message type name (`^[A-Z][A-Za-z0-9]*$`) for a path: `home1/team` → `Home1Team`.
fn camel(path: &str) -> String {
    let mut name = String::new();
    for word in path.split(|c: char| !c.is_ascii_alphanumeric()).filter(|w| !w.is_empty()) {
        let mut chars = word.chars();
        if let Some(first) = chars.next() {
            name.push(first.to_ascii_uppercase());
            name.extend(chars);
        }
    }
    if !name.starts_with(|c: char| c.is_ascii_uppercase()) {
        name.insert(0, 'L');
    }
    name
}

/// The message types of one file: a name per distinct definition.
#[derive(Default)]
pub(super) struct TypeNames {
    definitions: BTreeMap<String, String>,
}

impl TypeNames {
    /// The name for `definition`, based on `path`: the same definition gets the same name, another
    /// one with the same base name a numbered one.
    fn name(&mut self, path: &str, definition: &str) -> String {
        let base = camel(path);
        let mut name = base.clone();
        let mut n = 2;
        while let Some(existing) = self.definitions.get(&name) {
            if existing == definition {
                return name;
            }
            name = format!("{base}{n}");
            n += 1;
        }
        self.definitions.insert(name.clone(), definition.to_owned());
        name
    }
}

/// How one table is written: its topic, schema and message layout.
#[derive(Debug, PartialEq)]
pub(super) struct TableCodec {
    /// `/behavior/...`.
    pub topic: String,
    /// The top-level type, `nbh_trace/msg/<Name>`.
    pub schema_name: String,
    /// The `ros2msg` schema text (top-level definition, then the layers' types).
    pub schema_text: String,
    /// Words of the `stepped` mask.
    pub mask_words: usize,
    /// Columns of each layer.
    pub widths: Vec<usize>,
}

/// The common leading path segments of `paths`, leaving each path at least its last segment.
fn common_prefix<'a>(paths: &[&'a str]) -> Vec<&'a str> {
    let split: Vec<Vec<&str>> = paths.iter().map(|p| p.split('/').collect()).collect();
    let mut prefix = Vec::new();
    let shortest = split.iter().map(|s| s.len().saturating_sub(1)).min().unwrap_or(0);
    for i in 0..shortest {
        let segment = split[0][i];
        if split.iter().any(|s| s[i] != segment) {
            break;
        }
        prefix.push(segment);
    }
    prefix
}

/// The field lines of a layer's columns: `float64 <field> # <name> (<kind>)`.
fn column_lines(columns: &[(&str, &str)]) -> String {
    let fields = field_names(columns.iter().map(|c| c.0));
    let mut text = String::new();
    for (field, (name, kind)) in fields.iter().zip(columns) {
        text.push_str(&format!("float64 {field} # {name} ({kind})\n"));
    }
    text
}

/// The codec of a table with layers `paths` (each with its columns' names and kinds) of `program`.
pub(super) fn table_codec(program: &str, layers: &[(&str, Vec<(&str, &str)>)], types: &mut TypeNames) -> TableCodec {
    let paths: Vec<&str> = layers.iter().map(|l| l.0).collect();
    let mask_words = layers.len().div_ceil(64).max(1);
    let mut top = format!(
        "# nbh trace; original names and kinds: channel metadata nbh.layers\nuint64 tick\nuint64[{mask_words}] stepped # bit l: layer l stepped\n"
    );
    let mut nested = String::new();
    let topic = if let [(path, columns)] = layers {
        top.push_str(&column_lines(columns));
        format!("/behavior/{path}")
    } else {
        let prefix = common_prefix(&paths);
        let rests: Vec<String> =
            paths.iter().map(|p| p.split('/').skip(prefix.len()).collect::<Vec<_>>().join("/")).collect();
        let fields = field_names(rests.iter().map(String::as_str));
        let mut listed = BTreeSet::new();
        for ((rest, field), (_, columns)) in rests.iter().zip(&fields).zip(layers) {
            let definition = column_lines(columns);
            let last = rest.rsplit('/').next().unwrap_or(rest);
            let name = types.name(last, &definition);
            top.push_str(&format!("nbh_trace/{name} {field} # {rest}\n"));
            if listed.insert(name.clone()) {
                nested.push_str(&format!("{}\nMSG: nbh_trace/{name}\n{definition}", "=".repeat(80)));
            }
        }
        if prefix.is_empty() { format!("/behavior/{program}") } else { format!("/behavior/{}", prefix.join("/")) }
    };
    let name = types.name(topic.trim_start_matches("/behavior/"), &top);
    TableCodec {
        topic,
        schema_name: format!("nbh_trace/msg/{name}"),
        schema_text: top + &nested,
        mask_words,
        widths: layers.iter().map(|l| l.1.len()).collect(),
    }
}

/// A table's current message, kept from tick to tick as its 8-byte CDR fields (after the
/// encapsulation header): each tick sets the tick, clears the `stepped` mask and overwrites the
/// rows of the layers that stepped; the other layers keep their previous values (NaN before their
/// first row). It notes which fields differ from the previous message, so the MCAP writer need
/// not compare.
pub(super) struct TickMessage {
    /// The tick, the mask words, then every layer's values (as f64 bits).
    fields: Vec<u64>,
    /// First field of each layer's values.
    offsets: Vec<usize>,
    /// Columns of each layer.
    widths: Vec<usize>,
    /// The previous message's tick and mask.
    previous_head: Vec<u64>,
    /// Fields of the values that changed since the previous message, in the order they were set:
    /// the first `changed_values` entries (room for every value, so it is written without a
    /// branch).
    changed_value_fields: Box<[u32]>,
    changed_values: usize,
    /// All changed fields, once [`TickMessage::finish`] has put them together.
    changed: Vec<u32>,
    changed_known: bool,
}

impl TickMessage {
    /// The message of a table with `mask_words` mask words and layers of `widths` columns.
    pub(super) fn new(mask_words: usize, widths: &[usize]) -> Self {
        let head = 1 + mask_words;
        let mut fields = vec![0; head];
        let mut offsets = Vec::with_capacity(widths.len());
        for &w in widths {
            offsets.push(fields.len());
            fields.resize(fields.len() + w, f64::NAN.to_bits());
        }
        let values = fields.len() - head;
        Self {
            previous_head: fields[..head].to_vec(),
            fields,
            offsets,
            widths: widths.to_vec(),
            changed_value_fields: vec![0; values].into_boxed_slice(),
            changed_values: 0,
            changed: Vec::with_capacity(head + values),
            changed_known: false,
        }
    }

    /// Starts the message of `tick`: no layer stepped yet.
    #[inline]
    pub(super) fn start(&mut self, tick: u64) {
        let head = self.previous_head.len();
        self.previous_head.copy_from_slice(&self.fields[..head]);
        self.fields[0] = tick;
        self.fields[1..head].fill(0);
        self.changed_values = 0;
    }

    /// Puts layer `layer`'s row (as many values as it has columns) into the message and marks
    /// the layer as stepped; false if `values` has another length.
    #[inline]
    pub(super) fn set_row(&mut self, layer: usize, values: &[f64]) -> bool {
        if values.len() != self.widths[layer] {
            return false;
        }
        let first = self.offsets[layer];
        // Every bit kept but a NaN's (see `stored_bits`), compared as bits with what they replace.
        // No branch per value: most stay the same, and the few that change would be mispredicted.
        let mut changed = self.changed_values;
        for (i, (field, v)) in self.fields[first..first + values.len()].iter_mut().zip(values).enumerate() {
            let new = super::stored_bits(*v);
            // A row of a layer is set once per message, so there is room for each of its values.
            if let Some(slot) = self.changed_value_fields.get_mut(changed) {
                *slot = (first + i) as u32;
            }
            changed += usize::from(*field != new);
            *field = new;
        }
        self.changed_values = changed;
        self.fields[1 + layer / 64] |= 1 << (layer % 64);
        true
    }

    /// Completes the message once its rows are set: see [`TickMessage::changed`].
    pub(super) fn finish(&mut self) {
        self.changed.clear();
        let head = self.fields.iter().zip(&self.previous_head).enumerate();
        self.changed.extend(head.filter(|(_, (a, b))| a != b).map(|(i, _)| i as u32));
        let values = self.changed_value_fields.get(..self.changed_values);
        // More changes than values: a layer was set twice; the fields are then not known.
        self.changed_known = values.is_some();
        self.changed.extend_from_slice(values.unwrap_or_default());
    }

    /// The message's 8-byte fields (the encapsulation header [`ENCAPSULATION`] goes before them).
    pub(super) fn fields(&self) -> &[u64] {
        &self.fields
    }

    /// The fields (0 = the tick) that differ from the previous message, as of
    /// [`TickMessage::finish`]; ascending when the rows were set in layer order, each once. `None`
    /// if a layer's row was set twice in the message.
    pub(super) fn changed(&self) -> Option<&[u32]> {
        self.changed_known.then_some(&self.changed[..])
    }
}

/// A decoded message: the tick, the `stepped` words and the values (8 bytes each, unparsed).
pub(super) struct Decoded<'a> {
    pub tick: u64,
    pub stepped: Vec<u64>,
    pub values: &'a [u8],
}

/// Decodes a message of `mask_words` words and `columns` values, or says what is wrong with it.
pub(super) fn decode(data: &[u8], mask_words: usize, columns: usize) -> Result<Decoded<'_>, String> {
    let expected = ENCAPSULATION.len() + 8 * (1 + mask_words + columns);
    if data.len() != expected {
        return Err(format!("message has {} bytes, but a tick of {columns} values has {expected}", data.len()));
    }
    if data[..2] != ENCAPSULATION[..2] {
        return Err(format!(
            "message starts with {:02x} {:02x}, not the little-endian CDR header 00 01",
            data[0], data[1]
        ));
    }
    let word = |i: usize| {
        let mut b = [0; 8];
        b.copy_from_slice(&data[4 + 8 * i..12 + 8 * i]);
        u64::from_le_bytes(b)
    };
    Ok(Decoded {
        tick: word(0),
        stepped: (1..=mask_words).map(word).collect(),
        values: &data[4 + 8 * (1 + mask_words)..],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Foxglove's and rosidl's rule for ROS 2 field names.
    fn legal(name: &str) -> bool {
        let mut words = name.split('_');
        name.starts_with(|c: char| c.is_ascii_lowercase())
            && words.all(|w| !w.is_empty() && w.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit()))
    }

    #[test]
    fn column_names_map_to_legal_distinct_fields() {
        let names = [
            "KickBall",
            "desired.KickBall",
            "target.KickBall.gait.x",
            "gait.x",
            "home1.x",
            "IMUPitch",
            "y\\z",
            "__",
            "2nd",
            "kick_ball",
            "tick_",
            "Ünïcode name",
        ];
        let fields = field_names(names);
        assert_eq!(
            fields,
            [
                "kick_ball",
                "desired_kick_ball",
                "target_kick_ball_gait_x",
                "gait_x",
                "home1_x",
                "imu_pitch",
                "y_z",
                "c",
                "c_2nd",
                "kick_ball_2",
                "tick_2",
                "n_code_name",
            ]
        );
        assert!(fields.iter().all(|f| legal(f)), "{fields:?}");
        let mut types = TypeNames::default();
        let servo = vec![("Follow", "activation"), ("position", "actuator")];
        let layers = vec![
            ("home1/team/player/soccer", vec![("KickBall", "activation")]),
            ("home1/team/player/left_leg/knee/servo", servo.clone()),
            ("home1/team/player/right_leg/knee/servo", servo),
        ];
        let codec = table_codec("nimbro", &layers, &mut types);
        assert_eq!(codec.topic, "/behavior/home1/team/player");
        assert_eq!(codec.schema_name, "nbh_trace/msg/Home1TeamPlayer");
        assert_eq!((codec.mask_words, codec.widths.clone()), (1, vec![1, 2, 2]));
        let rule = "=".repeat(80);
        assert_eq!(
            codec.schema_text,
            format!(
                "# nbh trace; original names and kinds: channel metadata nbh.layers\nuint64 tick\n\
                 uint64[1] stepped # bit l: layer l stepped\n\
                 nbh_trace/Soccer soccer # soccer\n\
                 nbh_trace/Servo left_leg_knee_servo # left_leg/knee/servo\n\
                 nbh_trace/Servo right_leg_knee_servo # right_leg/knee/servo\n\
                 {rule}\nMSG: nbh_trace/Soccer\nfloat64 kick_ball # KickBall (activation)\n\
                 {rule}\nMSG: nbh_trace/Servo\nfloat64 follow # Follow (activation)\nfloat64 position # position (actuator)\n"
            )
        );
        let world = table_codec("world", &[("world", vec![("ball.x", "sensor")])], &mut types);
        assert_eq!(world.topic, "/behavior/world");
        assert!(
            world
                .schema_text
                .ends_with("uint64[1] stepped # bit l: layer l stepped\nfloat64 ball_x # ball.x (sensor)\n")
        );
        let flat = table_codec("demo", &[("a", vec![]), ("b", vec![])], &mut types);
        assert_eq!(flat.topic, "/behavior/demo");
    }

    #[test]
    fn every_nan_is_stored_as_the_one_nan() {
        let (negative, payload) = (-f64::NAN, f64::from_bits(0x7ff8_dead_beef_0001));
        let mut message = TickMessage::new(1, &[2]);
        message.start(0);
        assert!(message.set_row(0, &[negative, payload]));
        message.finish();
        assert_eq!(&message.fields()[2..], &[f64::NAN.to_bits(); 2]);
        // Another NaN next tick is no change: the stored bits are the same.
        message.start(1);
        assert!(message.set_row(0, &[f64::NAN, negative]));
        message.finish();
        assert_eq!(message.changed(), Some(&[0][..]));
        assert_eq!(super::super::stored_bits(-0.0), (-0.0f64).to_bits(), "only NaNs are replaced");
    }

    #[test]
    fn messages_round_trip_bit_exact() {
        let values = [f64::NAN, -0.0, f64::from_bits(0x7ff8_dead_beef_0001), 1e-300, f64::INFINITY];
        // Layers 0 and 2 of three step at tick 42: layer 1 keeps its row of tick 41.
        let mut message = TickMessage::new(1, &[2, 1, 2]);
        message.start(41);
        assert!(message.set_row(1, &[7.0]));
        message.start(42);
        assert!(!message.set_row(0, &values[..1]), "a row of the wrong width is refused");
        assert!(message.set_row(0, &values[..2]) && message.set_row(2, &values[3..]));
        // Fields: 0 the tick, 1 the mask, 2..=6 the values; layer 0's NaN stays NaN (same bits).
        message.finish();
        assert_eq!(message.changed(), Some(&[0, 1, 3, 5, 6][..]));
        // A layer set again and again within one message: its changes are no longer known.
        let mut twice = TickMessage::new(1, &[2, 1, 2]);
        twice.start(1);
        for v in [1.0, 2.0, 3.0] {
            assert!(twice.set_row(0, &[v, v]));
        }
        twice.finish();
        assert_eq!(twice.changed(), None);
        let bytes = |m: &TickMessage| {
            let mut out = ENCAPSULATION.to_vec();
            m.fields().iter().for_each(|f| out.extend_from_slice(&f.to_le_bytes()));
            out
        };
        let mut out = bytes(&message);
        assert_eq!(out.len(), 4 + 8 * 7);
        let values = [values[0], values[1], 7.0, values[3], values[4]];
        assert_eq!(&out[..20], &[0, 1, 0, 0, 42, 0, 0, 0, 0, 0, 0, 0, 5, 0, 0, 0, 0, 0, 0, 0]);
        let d = decode(&out, 1, 5).unwrap();
        assert_eq!((d.tick, d.stepped.as_slice()), (42, &[5][..]));
        let back: Vec<u64> = d.values.chunks_exact(8).map(|b| u64::from_le_bytes(b.try_into().unwrap())).collect();
        assert_eq!(back, values.map(f64::to_bits));
        assert!(decode(&out, 1, 4).err().unwrap().contains("a tick of 4 values has 52"));
        out[1] = 0;
        assert!(decode(&out, 1, 5).err().unwrap().contains("not the little-endian CDR header"));
        // Bit l % 64 of word l / 64, past the first byte and the first word.
        let mut wide = TickMessage::new(2, &[0; 70]);
        wide.start(0);
        assert!(wide.set_row(9, &[]) && wide.set_row(69, &[]));
        let wide = bytes(&wide);
        let d = decode(&wide, 2, 0).unwrap();
        assert_eq!(d.stepped, [1 << 9, 1 << 5]);
    }
}
