// Exclusive prefix sum (compute) of a u32 array, in blocks of 1024 with a recursive scan of the block sums; the total lands after the last element.
//
// A scan of n elements is planned on the CPU (src/passes/scan.rs): level 0
// scans `input` into `output` block by block and writes each block's sum to
// `sums`; each further level scans the previous level's sums in place; then
// `add_*` passes walk back down adding each block's scanned offset. Every
// level writes its total at index n, so output[n] is the grand total.
// Sums saturate at 2³² − 1 (a total that large reads as an overflow on the CPU).
// Defines: SUMS — a level above 0, reading and writing `sums`.

struct ScanParams {
    // Elements at this level.
    n: u32,
    // Where this level reads (input or sums) and writes (output or sums).
    in_offset: u32,
    out_offset: u32,
    // Where this level's block sums go (scan) or are read from (add).
    sum_offset: u32,
}

@group(0) @binding(0) var<uniform> sp: ScanParams;
@group(0) @binding(1) var<storage, read> input: array<u32>;
@group(0) @binding(2) var<storage, read_write> output: array<u32>;
@group(0) @binding(3) var<storage, read_write> sums: array<u32>;

const BLOCK: u32 = 1024u;

// a + b, saturating at 2³² − 1: a list total past u32 must read as "too large", never wrap to a small number.
fn sat_add(a: u32, b: u32) -> u32 {
    let s = a + b;
    return select(s, 0xffffffffu, s < a);
}

// Blocks of this level; a 2D dispatch may launch a few more workgroups than that.
fn n_blocks() -> u32 {
    return (sp.n + BLOCK - 1u) / BLOCK;
}

// Level 0 reads `input` and writes `output`; further levels (SUMS) scan the
// block sums in place. One body each for scan and add, the level chosen here.
fn load(i: u32) -> u32 {
    if (i >= sp.n) {
        return 0u;
    }
#if SUMS
    return sums[sp.in_offset + i];
#else
    return input[sp.in_offset + i];
#endif
}

fn stored(i: u32) -> u32 {
#if SUMS
    return sums[sp.out_offset + i];
#else
    return output[sp.out_offset + i];
#endif
}

fn store(i: u32, v: u32) {
#if SUMS
    sums[sp.out_offset + i] = v;
#else
    output[sp.out_offset + i] = v;
#endif
}

// Scan steps: one invocation per block of BLOCK elements, 64 blocks a
// workgroup, each a sequential running sum: no shared memory and no barriers,
// which llvmpipe runs slowly (a 256-thread Hillis-Steele scan per block was
// the binning pass's largest step at 100,000 lights). Saturating addition is
// associative, so the sums are those of any order.
@compute @workgroup_size(64, 1, 1)
fn scan(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let block = (wid.x + wid.y * nwg.x) * 64u + lid;
    if (block >= max(n_blocks(), 1u)) {
        return;
    }
    let base = block * BLOCK;
    let end = min(base + BLOCK, sp.n);
    var run = 0u;
    for (var i = base; i < end; i++) {
        let v = load(i);
        store(i, run);
        run = sat_add(run, v);
    }
    sums[sp.sum_offset + block] = run;
    if (sp.n <= BLOCK) {
        store(sp.n, run);
    }
}

// Adds each block's scanned offset (sums[sum_offset + block]) to its elements; the total comes from the level above.
@compute @workgroup_size(256, 1, 1)
fn add(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let block = wid.x + wid.y * nwg.x;
    if (block >= n_blocks()) {
        return;
    }
    let offset = sums[sp.sum_offset + block];
    for (var k = 0u; k < 4u; k++) {
        let i = block * BLOCK + lid * 4u + k;
        if (i < sp.n) {
            store(i, sat_add(stored(i), offset));
        }
    }
    if (block == 0u && lid == 0u) {
        store(sp.n, sums[sp.sum_offset + n_blocks()]);
    }
}
