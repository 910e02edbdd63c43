//! One spelling per variant for the small enums that users type and read (`Mode`, `Objective`,
//! `Method`, `SimMode`): [`named_enum!`] takes the enum with the name of each variant and derives from
//! that single table the command-line values (`clap::ValueEnum`), the serde form (the TOML scenario,
//! the JSON output), [`Display`](std::fmt::Display) and [`FromStr`](std::str::FromStr). So a flag, a
//! scenario key, a JSON field and a printed report can never spell a variant differently.

/// Defines an enum of unit variants, each with its one name (`Variant = "name"`), and implements
/// `ALL` (every variant, in declaration order), `NAMES`, `name()`, `Display`, `FromStr`, `Serialize`,
/// `Deserialize` and `clap::ValueEnum` from those names.
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $text:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $( $(#[$vmeta])* $variant ),+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: [$name; [$($text),+].len()] = [$($name::$variant),+];
            /// The name of each variant of [`Self::ALL`], in the same order.
            pub const NAMES: [&'static str; [$($text),+].len()] = [$($text),+];

            /// The one spelling of this variant: on the command line, in files and in reports.
            pub fn name(self) -> &'static str {
                match self {
                    $( $name::$variant => $text ),+
                }
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = $crate::names::UnknownName;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Self::ALL
                    .into_iter()
                    .find(|v| v.name() == s)
                    .ok_or_else(|| $crate::names::UnknownName { found: s.to_string(), expected: &Self::NAMES })
            }
        }

        impl ::serde::Serialize for $name {
            fn serialize<S: ::serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                serializer.serialize_str(self.name())
            }
        }

        impl<'de> ::serde::Deserialize<'de> for $name {
            fn deserialize<D: ::serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                let text = <::std::borrow::Cow<'de, str> as ::serde::Deserialize>::deserialize(deserializer)?;
                text.parse().map_err(|_| <D::Error as ::serde::de::Error>::unknown_variant(&text, &Self::NAMES))
            }
        }

        impl ::clap::ValueEnum for $name {
            fn value_variants<'a>() -> &'a [Self] {
                &Self::ALL
            }

            fn to_possible_value(&self) -> Option<::clap::builder::PossibleValue> {
                Some(::clap::builder::PossibleValue::new(self.name()))
            }
        }
    };
}

pub(crate) use named_enum;

/// A name that is not one of an enum's names.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown name {found:?} (expected one of: {})", expected.join(", "))]
pub struct UnknownName {
    /// What was given.
    pub found: String,
    /// The names that exist.
    pub expected: &'static [&'static str],
}

#[cfg(test)]
mod tests {
    use crate::analysis::methods::Method;
    use crate::analysis::simulate::SimMode;
    use crate::scenario::{Mode, Objective};
    use clap::ValueEnum;
    use serde::{de::DeserializeOwned, Serialize};
    use std::fmt::{Debug, Display};
    use std::str::FromStr;

    /// Every variant's name reaches clap, serde (JSON) and Display unchanged, and parses back to the
    /// variant through each of them.
    fn round_trips<T>(all: &[T], names: &[&str])
    where
        T: Copy
            + PartialEq
            + Debug
            + Display
            + FromStr
            + ValueEnum
            + Serialize
            + DeserializeOwned
            + Send
            + Sync
            + 'static,
    {
        assert_eq!(all.len(), names.len());
        for (&v, &name) in all.iter().zip(names) {
            assert_eq!(v.to_string(), name);
            assert_eq!(<T as FromStr>::from_str(name).ok(), Some(v));
            assert_eq!(serde_json::to_value(v).unwrap(), serde_json::Value::String(name.into()));
            assert_eq!(serde_json::from_value::<T>(serde_json::Value::String(name.into())).unwrap(), v);
            let cmd = clap::Command::new("t").arg(clap::Arg::new("x").long("x").value_parser(clap::value_parser!(T)));
            let got = cmd.try_get_matches_from(["t", "--x", name]).unwrap();
            assert_eq!(got.get_one::<T>("x"), Some(&v));
        }
        let bogus = "no-such-name";
        assert!(<T as FromStr>::from_str(bogus).is_err());
        let e = serde_json::from_value::<T>(serde_json::Value::String(bogus.into())).unwrap_err().to_string();
        assert!(e.contains("unknown variant") && e.contains(names[0]), "{e}");
    }

    #[test]
    fn each_enum_spells_each_variant_once_for_clap_serde_and_display() {
        round_trips(&Mode::ALL, &["2d", "3d"]);
        round_trips(&Objective::ALL, &["paper", "time"]);
        round_trips(&Method::ALL, &["3d-mdp", "3d-mdp-time", "2d-mdp", "greedy"]);
        round_trips(&SimMode::ALL, &["grid", "continuous"]);
    }

    #[test]
    fn a_scenario_file_reads_the_same_names() {
        #[derive(serde::Deserialize)]
        struct Key {
            objective: Objective,
        }
        let k: Key = toml::from_str("objective = \"time\"").unwrap();
        assert_eq!(k.objective, Objective::Time);
        let e = toml::from_str::<Key>("objective = \"fast\"").err().unwrap().to_string();
        assert!(e.contains("unknown variant `fast`, expected `paper` or `time`"), "{e}");
    }
}
