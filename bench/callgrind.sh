# Sourced by the benchmark scripts that count instructions (compare/run.sh, pinocchio/run.sh,
# measure.sh).
#
# callgrind_total COMMAND...: the instructions callgrind counted over COMMAND's whole run.
# A run that does not end cleanly fails with one line naming the command and valgrind's reason:
# an instruction this valgrind cannot decode (3.19 stops at the register form of AVX's vmovq,
# which the compiler may emit anywhere) kills the program with SIGILL, and the count of the
# part that ran, printed all the same, would otherwise pass for the whole.
callgrind_total() {
    local log status=0
    log=$(mktemp)
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" >/dev/null 2>"$log" || status=$?
    if [ "$status" -ne 0 ]; then
        local why
        why=$(grep -m1 -E "unhandled instruction|Unrecognised instruction|Process terminating" "$log" | sed 's/^==[0-9]*== //')
        echo "callgrind: \`$*\` exited with status $status${why:+ ($why)}" >&2
        rm -f "$log"
        return 1
    fi
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$log"
    rm -f "$log"
}
