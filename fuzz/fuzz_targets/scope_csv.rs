//! The oscilloscope CSV reader: any bytes return; what reads has strictly increasing, finite
//! time and as many outputs as times.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let opts = piezogrip_ident::CsvOptions {
        min_samples: 1,
        ..piezogrip_ident::CsvOptions::default()
    };
    if let Ok(rec) = piezogrip_ident::read_csv(data, &opts) {
        assert_eq!(rec.time.len(), rec.output.len());
        assert!(rec.time.iter().all(|t| t.is_finite()));
        assert!(rec.time.windows(2).all(|w| w[1] > w[0]));
    }
});
