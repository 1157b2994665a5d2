# Sourced by the app tests (tests/apps/test_*.sh): a scratch folder removed on exit, the
# reporters (ok / bad / check), a check for left-over temporary files and compare_npy.
# Usage: . "$(dirname "${BASH_SOURCE[0]}")/common.sh"; scratch_dir WORK spnerf_name
set -u
fail=0
# scratch_dir VAR NAME: VAR = a fresh folder under $TMPDIR (NAME.XXXXXX), removed on exit.
scratch_dir () {
  local d
  d=$(mktemp -d "${TMPDIR:-/tmp}/$2.XXXXXX") || { echo "FAIL: mktemp"; exit 1; }
  printf -v "$1" '%s' "$d"
  trap "rm -rf '$d'" EXIT
}
ok () { echo "ok: $1"; }
bad () { echo "FAIL: $1"; fail=1; }
check () { # name status
  if [ "$2" -eq 0 ]; then echo "ok   $1"; else echo "FAIL $1"; fail=1; fi
}
# no_temporaries DIR: atomic writes leave no *.tmp.* behind
no_temporaries () {
  ls -A "$1" | grep -q '\.tmp\.' && { echo "FAIL temporary files left"; fail=1; }
  return 0
}
# compare_npy OUT.npy EXPECTED.npy TOL [normalize]: same shape, max abs difference of two
# float32 .npy files <= TOL (with `normalize`: EXPECTED's rows scaled to unit length first)
compare_npy () {
  python3 - "$@" <<'PY'
import ast, math, struct, sys
def load(p):
    b = open(p, 'rb').read()
    assert b[:6] == b'\x93NUMPY', p
    if b[6] == 1:
        hl = struct.unpack('<H', b[8:10])[0]; st = 10
    else:
        hl = struct.unpack('<I', b[8:12])[0]; st = 12
    h = ast.literal_eval(b[st:st + hl].decode('latin1'))
    assert h['descr'] == '<f4' and not h['fortran_order'], h
    n = 1
    for d in h['shape']: n *= d
    return tuple(h['shape']), struct.unpack('<%df' % n, b[st + hl:st + hl + 4 * n])
sa, a = load(sys.argv[1]); sb, b = load(sys.argv[2])
assert sa == sb, (sa, sb)
if len(sys.argv) > 4:
    cols = sb[1]; nb = []
    for r in range(sb[0]):
        row = b[r * cols:(r + 1) * cols]; s = max(math.sqrt(sum(x * x for x in row)), 1e-12)
        nb += [x / s for x in row]
    b = nb
err = max(abs(x - y) for x, y in zip(a, b))
print("   max abs diff %.3g" % err)
assert err <= float(sys.argv[3]), err
PY
}
