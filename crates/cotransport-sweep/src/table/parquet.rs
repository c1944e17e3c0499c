//! The table as Parquet, through parquet's low-level column writer (no `arrow` feature, no
//! compression codecs: see the crate docs for the build-time figures). One row group; a column
//! that may be missing is `OPTIONAL` (definition level 0 for a missing value), the others
//! `REQUIRED`; text is `BYTE_ARRAY` annotated as UTF-8. The key-value metadata holds the sweep's
//! hash (`cotransport.sweep_hash`) and the column dictionary (`cotransport.columns`, the same
//! JSON as `columns.json`). Dictionary encoding and statistics are off and `created_by` is fixed,
//! so the bytes are a function of the rows alone.

use std::sync::Arc;

use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterVersion};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use super::{Data, Table};
use crate::error::SweepError;

fn fail(e: impl std::fmt::Display) -> SweepError {
    SweepError::invalid("runs.parquet", e.to_string())
}

/// Values and definition levels of an optional column (`values` holds only the present ones).
fn split<T: Clone>(v: &[Option<T>]) -> (Vec<T>, Vec<i16>) {
    let values = v.iter().flatten().cloned().collect();
    let levels = v.iter().map(|x| i16::from(x.is_some())).collect();
    (values, levels)
}

impl Table {
    /// The Parquet schema of the table.
    fn parquet_schema(&self) -> Result<Type, SweepError> {
        let fields = self
            .columns
            .iter()
            .map(|c| {
                let physical = match c.data {
                    Data::Int(_) => Physical::INT64,
                    Data::Float(_) => Physical::DOUBLE,
                    Data::Bool(_) => Physical::BOOLEAN,
                    Data::Text(_) => Physical::BYTE_ARRAY,
                };
                let mut b = Type::primitive_type_builder(&c.name, physical).with_repetition(
                    if c.nullable {
                        Repetition::OPTIONAL
                    } else {
                        Repetition::REQUIRED
                    },
                );
                if matches!(c.data, Data::Text(_)) {
                    b = b.with_logical_type(Some(LogicalType::String));
                }
                b.build().map(Arc::new).map_err(fail)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Type::group_type_builder("sweep")
            .with_fields(fields)
            .build()
            .map_err(fail)
    }

    /// The Parquet bytes.
    pub fn to_parquet(&self) -> Result<Vec<u8>, SweepError> {
        let schema = Arc::new(self.parquet_schema()?);
        let props = WriterProperties::builder()
            .set_writer_version(WriterVersion::PARQUET_1_0)
            .set_compression(Compression::UNCOMPRESSED)
            .set_dictionary_enabled(false)
            .set_statistics_enabled(EnabledStatistics::None)
            .set_created_by("cotransport-sweep".to_owned())
            .set_key_value_metadata(Some(vec![
                KeyValue::new("cotransport.sweep_hash".to_owned(), self.hash.clone()),
                KeyValue::new("cotransport.columns".to_owned(), self.dictionary_json()),
            ]))
            .build();
        let mut out = Vec::new();
        {
            let mut writer =
                SerializedFileWriter::new(&mut out, schema, Arc::new(props)).map_err(fail)?;
            let mut group = writer.next_row_group().map_err(fail)?;
            for c in &self.columns {
                let mut col = group
                    .next_column()
                    .map_err(fail)?
                    .ok_or_else(|| fail(format!("no column writer for {}", c.name)))?;
                let nullable = c.nullable;
                macro_rules! write {
                    ($t:ty, $v:expr, $map:expr) => {{
                        let (values, levels) = split($v);
                        let values: Vec<_> = values.into_iter().map($map).collect();
                        col.typed::<$t>()
                            .write_batch(&values, nullable.then_some(&levels[..]), None)
                            .map_err(fail)?;
                    }};
                }
                match &c.data {
                    Data::Int(v) => write!(Int64Type, v, |x| x),
                    Data::Float(v) => write!(DoubleType, v, |x| x),
                    Data::Bool(v) => write!(BoolType, v, |x| x),
                    Data::Text(v) => write!(ByteArrayType, v, |s: String| ByteArray::from(
                        s.into_bytes()
                    )),
                }
                col.close().map_err(fail)?;
            }
            group.close().map_err(fail)?;
            writer.close().map_err(fail)?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    use crate::{Sweep, Table, run_one};

    /// The Parquet file read back by parquet's own row reader holds, field for field, what the
    /// CSV holds: a finished run, a diverged one (its figures null), the metadata.
    #[test]
    fn parquet_reads_back_as_the_csv() {
        let sweep = Sweep::from_toml(
            r#"
name = "t"
base = "paper-hexarotor"
[[vary]]
path = "duration"
kind = "grid"
values = [1.0]
[[vary]]
path = "events[0].at"
kind = "grid"
values = [0.5]
[[vary]]
path = "initial.angular_velocity"
kind = "grid"
values = [[0.0, 0.0, 0.0], [2e3, 3e3, 1e3]]
"#,
        )
        .unwrap();
        let rows: Vec<_> = (0..sweep.len()).map(|i| run_one(&sweep, i)).collect();
        let table = Table::from_rows(&sweep, rows).unwrap();
        let csv = String::from_utf8(table.to_csv().unwrap()).unwrap();
        let mut file = tempfile::tempfile().unwrap();
        std::io::Write::write_all(&mut file, &table.to_parquet().unwrap()).unwrap();
        let reader = SerializedFileReader::new(file).unwrap();
        let meta = reader.metadata().file_metadata();
        assert_eq!(meta.num_rows(), 2);
        let kv = meta.key_value_metadata().unwrap();
        assert!(
            kv.iter()
                .any(|k| k.key == "cotransport.sweep_hash"
                    && k.value.as_deref() == Some(sweep.hash()))
        );
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let mut n = 0;
        for (row, line) in reader.get_row_iter(None).unwrap().zip(lines) {
            let row = row.unwrap();
            let mut csv_fields = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(line.as_bytes());
            let record = csv_fields.records().next().unwrap().unwrap();
            let fields: Vec<_> = row.get_column_iter().collect();
            assert_eq!(fields.len(), header.len());
            for (((name, field), expected), column) in fields.iter().zip(&record).zip(&header) {
                assert_eq!(name.as_str(), *column);
                let text = match field {
                    Field::Null => String::new(),
                    Field::Bool(b) => b.to_string(),
                    Field::Long(i) => i.to_string(),
                    Field::Double(x) => ryu::Buffer::new().format(*x).to_owned(),
                    Field::Str(s) => s.clone(),
                    other => panic!("{column}: unexpected {other:?}"),
                };
                assert_eq!(text, expected, "{column}");
            }
            n += 1;
        }
        assert_eq!(n, 2);
        assert!(csv.contains(",diverged,false,"), "{csv}");
    }
}
