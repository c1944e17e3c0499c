//! The table as CSV: a header of column names (units as suffixes, the meaning in
//! `columns.json`), one line per run; reals in their shortest round-trip form (ryu), so the
//! file reads back to the same bits; a missing value is an empty field.

use super::{Data, Table};
use crate::error::SweepError;

impl Table {
    /// The CSV bytes.
    pub fn to_csv(&self) -> Result<Vec<u8>, SweepError> {
        let fail = |e: csv::Error| SweepError::invalid("runs.csv", e.to_string());
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        w.write_record(self.columns.iter().map(|c| c.name.as_str()))
            .map_err(fail)?;
        let mut float = ryu::Buffer::new();
        let mut record: Vec<String> = Vec::with_capacity(self.columns.len());
        for i in 0..self.len() {
            record.clear();
            for c in &self.columns {
                record.push(match &c.data {
                    Data::Int(v) => v[i].map(|x| x.to_string()).unwrap_or_default(),
                    Data::Float(v) => v[i]
                        .map(|x| {
                            if x.is_finite() {
                                float.format(x).to_owned()
                            } else {
                                x.to_string()
                            }
                        })
                        .unwrap_or_default(),
                    Data::Bool(v) => v[i].map(|x| x.to_string()).unwrap_or_default(),
                    Data::Text(v) => v[i].clone().unwrap_or_default(),
                });
            }
            w.write_record(&record).map_err(fail)?;
        }
        w.into_inner()
            .map_err(|e| SweepError::invalid("runs.csv", e.to_string()))
    }
}
