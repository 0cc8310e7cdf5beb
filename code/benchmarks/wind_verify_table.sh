#!/bin/bash
# The verify table of docs/wind_verification.md: real `windswarm verify` output for each fault,
# on a copy of the default dataset (symlinks for untouched files, real copies of damaged ones).
# usage: bash code/benchmarks/wind_verify_table.sh [OUT_DIR]   (run from the repository root,
# with the 60 default fields in wind_data/; the three regenerations take ~1 CPU-min each;
# the perturbed/forcing files come from code/benchmarks/wind_tolerance.py --work /tmp/wind_tolerance)
set -u
export OMP_NUM_THREADS=1
ROOT=$(pwd); SRC=$ROOT/wind_data; OUT=${1:-/tmp/wind_verify_table}; mkdir -p "$OUT"
WORK=$(mktemp -d); W=$WORK/wind_data; TOL=${TOL:-/tmp/wind_tolerance}
fresh() { rm -rf "$WORK"; mkdir -p "$W"; for f in "$SRC"/wind_*.nc; do ln -s "$f" "$W"/; done
          cp "$SRC"/index.csv "$SRC"/SHA256SUMS "$SRC"/fingerprints.nc4 "$W"/; }
own() { rm "$W/$1"; cp "$SRC/$1" "$W/$1"; }
run() { (cd "$WORK" && echo "\$ windswarm verify wind_data ${2:-}" \
         && windswarm verify wind_data ${2:-} 2>&1 | grep -v "bit-identical  $"; echo "(exit status ${PIPESTATUS[0]})") > "$OUT/$1.txt"; }
flip() { python -c "p='$1'; d=bytearray(open(p,'rb').read()); d[len(d)//2]^=0xFF; open(p,'wb').write(d)"; }
rewrite() { python -c "
import xarray as xr; ds = xr.open_dataset('$SRC/wind_005.nc', decode_times=False).load()
$1
ds.to_netcdf('$W/tmp.nc')"; rm "$W/wind_005.nc"; mv "$W/tmp.nc" "$W/wind_005.nc"; }
record() { python -c "from windswarm.integrity import write_local_record; write_local_record('$1')"; }
generate() {  # generate PROFILE [ENV=VALUE]: field 005 regenerated, local record written
    (cd "$WORK" && env "${@:2}" windswarm generate-wind --config "$1" --id 5 \
        --out wind_data/wind_005.nc >> "$OUT/generate.log" 2>&1); }
fresh; run intact
fresh; own wind_005.nc; flip "$W/wind_005.nc"; run flipped_byte
fresh; own wind_005.nc; truncate -s 20000000 "$W/wind_005.nc"; run truncated
fresh; rm "$W/wind_005.nc"; run missing
fresh; cp "$SRC/wind_005.nc" "$W/wind_060.nc"; run extra_file
fresh; rm "$W"/wind_00[56].nc; ln -s "$SRC/wind_006.nc" "$W/wind_005.nc"; ln -s "$SRC/wind_005.nc" "$W/wind_006.nc"; run swapped
fresh; sed -i 's/^6,\(.*\),test,/6,\1,train,/' "$W/index.csv"; run split_relabelled
fresh; sed -i '/^5,/d' "$W/index.csv"; own wind_005.nc; truncate -s 20000000 "$W/wind_005.nc"; run row_deleted
fresh; echo "61,garbage" >> "$W/index.csv"; run garbage_row
fresh; rewrite "ds = ds.drop_vars('v')"; run missing_variable
fresh; rewrite "ds.attrs['seed'] = 123"; run seed_attribute
fresh; rm "$W/wind_005.nc"; generate "$ROOT/config/default.yaml" WINDSWARM_FFTW_EXTRA_FLAGS=FFTW_UNALIGNED
run other_hardware "--ids 5"
flip "$W/wind_005.nc"; run local_corrupted "--ids 5"
fresh; rm "$W/wind_005.nc"; sed 's/^seed: 0/seed: 1/' "$ROOT/config/default.yaml" > "$WORK/seed1.yaml"
generate "$WORK/seed1.yaml"; run another_seed "--ids 5"
for case in perturbed forcing; do
    fresh; rm "$W/wind_005.nc"; cp "$TOL/$case.nc" "$W/wind_005.nc"; record "$W/wind_005.nc"
    run "$case" "--ids 5"
done
# checkpoints: a copy with one file damaged, reported on its own
rm -rf "$WORK"; mkdir -p "$WORK"; cp -r "$ROOT/checkpoints" "$WORK/"
f=$(awk 'NR==1{print $2}' "$WORK/checkpoints/SHA256SUMS")
printf 'x' | dd of="$WORK/checkpoints/$f" bs=1 seek=100 conv=notrunc 2>/dev/null
(cd "$WORK" && echo "\$ windswarm verify --checkpoints checkpoints" \
    && windswarm verify --checkpoints checkpoints 2>&1; echo "(exit status $?)") > "$OUT/checkpoint.txt"
rm -rf "$WORK"
echo "verify outputs in $OUT"
