//! TRUSTED. Bounded lists for the typed readers (plans, scenarios, DSSE
//! envelopes): a list with a limit in its format keeps at most that many
//! items and only counts the rest, so the memory a hostile list costs is
//! the limit's, not the file's.

/// Deserializes a list of at most `max` items: past `max` the remaining
/// items are counted without being built (serde's `IgnoredAny`), then the
/// list is refused with `too_many(count)` (the validator's words for the
/// same limit, so the message does not depend on where the limit is met).
pub fn bounded_vec<'de, D, T>(
    d: D,
    max: usize,
    too_many: fn(usize) -> String,
) -> Result<Vec<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::Deserialize<'de>,
{
    d.deserialize_seq(Bounded {
        max,
        too_many,
        item: std::marker::PhantomData,
    })
}

/// [`bounded_vec`] for an optional list (JSON `null` is absent).
pub fn bounded_option<'de, D, T>(
    d: D,
    max: usize,
    too_many: fn(usize) -> String,
) -> Result<Option<Vec<T>>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::Deserialize<'de>,
{
    d.deserialize_option(BoundedOption(Bounded {
        max,
        too_many,
        item: std::marker::PhantomData,
    }))
}

struct Bounded<T> {
    max: usize,
    too_many: fn(usize) -> String,
    item: std::marker::PhantomData<T>,
}

impl<'de, T: serde::Deserialize<'de>> serde::de::Visitor<'de> for Bounded<T> {
    type Value = Vec<T>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a sequence") // serde's own word for a Vec
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
        let mut items = Vec::new();
        while items.len() < self.max {
            match seq.next_element()? {
                Some(item) => items.push(item),
                None => return Ok(items),
            }
        }
        let mut count = items.len();
        while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
            count += 1;
        }
        if count == items.len() {
            return Ok(items);
        }
        Err(serde::de::Error::custom((self.too_many)(count)))
    }
}

struct BoundedOption<T>(Bounded<T>);

impl<'de, T: serde::Deserialize<'de>> serde::de::Visitor<'de> for BoundedOption<T> {
    type Value = Option<Vec<T>>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        self.0.expecting(f)
    }

    fn visit_none<E>(self) -> Result<Self::Value, E> {
        Ok(None)
    }

    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(None)
    }

    fn visit_some<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_seq(self.0).map(Some)
    }
}
