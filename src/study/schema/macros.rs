//! [`settings_table!`]: one line per setting, everything else generated.

/// Declares a table of settings.
///
/// ```text
/// settings_table! {
///     /// `[monte_carlo]`: how much to simulate.
///     pub struct MonteCarlo / MonteCarloKey {
///         /// Trials per position.
///         Samples => samples: u32 = 1000, Def::required("samples").rule(Rule::at_least(1.0)).tui("samples");
///         /// A nested table: the variant carries the nested table's key.
///         Until(UntilKey) => until: Option<Until> = None, Def::optional("until").inline();
///     }
/// }
/// ```
///
/// Each line is `Variant => field: Type = default, def;`: the variant of
/// the key enum (`MonteCarloKey::Samples`), the field, its default (used
/// when an optional key is missing, and by `Default`), and its [`Def`]
/// (whose `doc` is the line's doc comment). `Type` implements [`Value`];
/// a nested table also implements [`Table`], and its variant names its key
/// type: `Variant(SubKey)`. After the key type, `label = field` makes a
/// list element name itself by that `String` field in messages.
///
/// Generated: the struct (with `Default`, `Clone`, `Debug`, `PartialEq`),
/// the key enum, `DEFS` and `KEYS`, and the [`Value`], [`Entry`], [`Table`]
/// and `serde::Deserialize` impls.
///
/// [`Def`]: crate::study::schema::Def
/// [`Value`]: crate::study::schema::Value
/// [`Table`]: crate::study::schema::Table
/// [`Entry`]: crate::study::schema::Entry
macro_rules! settings_table {
    (
        $(#[doc = $tdoc:literal])*
        $vis:vis struct $Name:ident / $Key:ident $(, label = $label:ident)? {
            $(
                $(#[doc = $doc:literal])*
                $Variant:ident $(($Sub:ty))? => $field:ident : $ty:ty = $default:expr, $def:expr;
            )*
        }
    ) => {
        $(#[doc = $tdoc])*
        #[derive(Clone, Debug, PartialEq)]
        $vis struct $Name {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        #[doc = concat!("A setting of [`", stringify!($Name), "`] (of a nested table: the setting inside it).")]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        $vis enum $Key {
            $( $(#[doc = $doc])* $Variant $(($Sub))?, )*
        }

        impl Default for $Name {
            fn default() -> Self {
                $Name { $( $field: $default, )* }
            }
        }

        const _: () = {
            use $crate::study::schema as __s;

            /// Positions of the fields in `DEFS`.
            #[allow(dead_code)]
            enum I { $($Variant),* }

            impl $Name {
                /// The definitions of the settings, in file order.
                pub const DEFS: &'static [__s::Def] = &[
                    $( __s::Def { doc: concat!($($doc, "\n",)* ""), ..$def }, )*
                ];
                /// The TOML keys, in file order.
                pub const KEYS: &'static [&'static str] = &[
                    $( $Name::DEFS[I::$Variant as usize].key, )*
                ];

                /// Writes every setting into `table`.
                pub fn write_fields(
                    &self,
                    table: &mut dyn ::toml_edit::TableLike,
                    fill: __s::Fill,
                ) {
                    __s::retain_keys(table, Self::KEYS);
                    $(
                        __s::write_field(
                            table, &Self::DEFS[I::$Variant as usize], &self.$field, Some(&{ let d: $ty = $default; d }), fill,
                        );
                    )*
                }
            }

            impl __s::Value for $Name {
                fn kind() -> String {
                    "table".to_owned()
                }

                fn deserialize<'de, D: ::serde::Deserializer<'de>>(
                    deserializer: D,
                ) -> Result<Self, D::Error> {
                    struct Visitor;
                    impl<'de> ::serde::de::Visitor<'de> for Visitor {
                        type Value = $Name;
                        fn expecting(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                            f.write_str("a table")
                        }
                        fn visit_map<A: ::serde::de::MapAccess<'de>>(
                            self,
                            mut map: A,
                        ) -> Result<$Name, A::Error> {
                            $( let mut $field: Option<$ty> = None; )*
                            while let Some(i) =
                                map.next_key_seed(__s::KeySeed($Name::KEYS))?
                            {
                                $(
                                    if i == I::$Variant as usize {
                                        $field = Some(map.next_value_seed(
                                            __s::ValueSeed::<$ty>::new(),
                                        )?);
                                        continue;
                                    }
                                )*
                                map.next_value::<::serde::de::IgnoredAny>()?;
                            }
                            Ok($Name {
                                $(
                                    $field: match $field {
                                        Some(v) => v,
                                        None => {
                                            let def = &$Name::DEFS[I::$Variant as usize];
                                            if def.required {
                                                return Err(::serde::de::Error::missing_field(def.key));
                                            }
                                            $default
                                        }
                                    },
                                )*
                            })
                        }
                    }
                    deserializer.deserialize_map(Visitor)
                }

                fn write(&self, def: &__s::Def, item: &mut ::toml_edit::Item) {
                    __s::write_table(def, item, |table, fill| {
                        self.write_fields(table, fill)
                    });
                }

                fn check(&self, _def: &__s::Def, at: &__s::KeyPath) -> Result<(), __s::InvalidStudy> {
                    $(
                        let def = &Self::DEFS[I::$Variant as usize];
                        __s::Value::check(&self.$field, def, &at.key(def.key))?;
                    )*
                    Ok(())
                }

                fn describe(at: &str, rows: &mut Vec<__s::KeyRow>) {
                    $(
                        let def = &Self::DEFS[I::$Variant as usize];
                        let key = __s::KeyRow::join(at, def.key);
                        let default: $ty = $default;
                        rows.push(__s::KeyRow::new(&key, def, <$ty as __s::Value>::kind(), &default));
                        <$ty as __s::Value>::describe(&key, rows);
                    )*
                }

                $(
                    fn label(&self) -> Option<&str> {
                        let label = self.$label.as_str();
                        (!label.trim().is_empty()).then_some(label)
                    }
                )?
            }

            impl __s::Entry for $Name {}

            impl __s::Table for $Name {
                type Key = $Key;

                #[allow(clippy::vec_init_then_push)]
                fn leaves() -> Vec<$Key> {
                    #[allow(unused_mut)]
                    let mut out = Vec::new();
                    $( __s::macros::leaf!(out, $Key, $Variant, $ty $(, $Sub)?); )*
                    out
                }

                fn defs_to(key: $Key, out: &mut Vec<&'static __s::Def>) {
                    $(
                        __s::macros::defs_to!(
                            key, out, $Key, $Variant, $ty, (&$Name::DEFS[I::$Variant as usize]) $(, $Sub)?
                        );
                    )*
                }

                fn cell(&self, key: $Key) -> Option<&dyn __s::Cell> {
                    $( __s::macros::cell!(key, $Key, $Variant, $ty, cell, (&self.$field) $(, $Sub)?); )*
                    None
                }

                fn cell_mut(&mut self, key: $Key) -> Option<&mut dyn __s::Cell> {
                    $( __s::macros::cell!(key, $Key, $Variant, $ty, cell_mut, (&mut self.$field) $(, $Sub)?); )*
                    None
                }
            }

            impl<'de> ::serde::Deserialize<'de> for $Name {
                fn deserialize<D: ::serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                    <$Name as __s::Value>::deserialize(deserializer)
                }
            }
        };
    };
}

/// `Table::leaves`: a setting, or every setting of a nested table.
macro_rules! leaf {
    ($out:ident, $K:ident, $V:ident, $ty:ty) => {
        $out.push($K::$V)
    };
    ($out:ident, $K:ident, $V:ident, $ty:ty, $Sub:ty) => {
        $out.extend(
            <$ty as $crate::study::schema::Table>::leaves()
                .into_iter()
                .map($K::$V),
        )
    };
}

/// `Table::defs_to`: this setting's definition, then the nested ones.
macro_rules! defs_to {
    ($key:ident, $out:ident, $K:ident, $V:ident, $ty:ty, $def:expr) => {
        if $key == $K::$V {
            $out.push($def);
            return;
        }
    };
    ($key:ident, $out:ident, $K:ident, $V:ident, $ty:ty, $def:expr, $Sub:ty) => {
        #[allow(irrefutable_let_patterns)]
        if let $K::$V(sub) = $key {
            $out.push($def);
            <$ty as $crate::study::schema::Table>::defs_to(sub, $out);
            return;
        }
    };
}

/// `Table::cell` and `Table::cell_mut`: the value, or the nested table's.
macro_rules! cell {
    ($key:ident, $K:ident, $V:ident, $ty:ty, $method:ident, $value:expr) => {
        if $key == $K::$V {
            return Some($value);
        }
    };
    ($key:ident, $K:ident, $V:ident, $ty:ty, $method:ident, $value:expr, $Sub:ty) => {
        #[allow(irrefutable_let_patterns)]
        if let $K::$V(sub) = $key {
            return <$ty as $crate::study::schema::Table>::$method($value, sub);
        }
    };
}

pub(crate) use {cell, defs_to, leaf, settings_table};
