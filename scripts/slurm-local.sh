#!/usr/bin/env bash
# A throwaway single-node Slurm cluster for tests and demos (Debian slurm-wlm and munge):
#
#   scripts/slurm-local.sh start [DIR]   munged, slurmctld and slurmd (all as root) with their
#                                        key, config, state and logs under DIR; prints the
#                                        SLURM_CONF to export; returns when the node is idle
#   scripts/slurm-local.sh stop [DIR]    stops the daemons that `start DIR` started and removes
#                                        what it created
#
# DIR defaults to $HELISYNTH_SLURM_DIR or /tmp/helisynth-slurm; it must be new or an empty
# folder (or a cluster folder of an earlier `start`, which is stopped first), and may hold only
# letters, digits and / . _ + @ - (it is written into slurm.conf). Nothing outside DIR is
# touched: munged listens on DIR/munge/munge.socket (not the system's /run/munge), the daemons
# use their own ports, and no systemd unit is involved, so it works in a container and on a CI
# machine that has never run Slurm. One cluster per DIR; callers that may run concurrently
# serialise with flock (tests/slurm_array_sweep.sh does).
#
# What `start` started and created is recorded in DIR/slurm-local.marker, which `stop` alone
# trusts: it signals a recorded pid only while that process is still the daemon it started
# (its name is munged, slurmctld or slurmd and its start time is the recorded one), never a
# process named by another *.pid file, and removes the files it created, then DIR if it made
# DIR and DIR is empty. A `start` that fails stops the daemons it had started.
#
# Environment (digits only): HELISYNTH_SLURM_TIMEOUT (seconds to wait for the node, default
# 60, at most 3600), HELISYNTH_SLURMCTLD_PORT and HELISYNTH_SLURMD_PORT (default: two free
# ports chosen by the kernel).
set -euo pipefail

cmd=${1:-}
dir=${2:-${HELISYNTH_SLURM_DIR:-/tmp/helisynth-slurm}}
marker_name=slurm-local.marker
# Everything `start` creates in DIR (the daemons write only inside these).
created=(log state spool munge slurm.conf munged.pid slurmctld.pid slurmd.pid "$marker_name")

# An error is one line: a newline of a value in it is shown as \n.
say() { local m="slurm-local.sh: $*"; printf '%s\n' "${m//$'\n'/\\n}" >&2; }
die() { say "$@"; exit 1; }
bad() { say "$@"; exit 2; }

# A whole number given in the environment: digits only (it is never evaluated as an
# expression), read as decimal, within [lo, hi].
env_number() {
  local name=$1 default=$2 lo=$3 hi=$4 value
  value=${!name:-$default}
  case "$value" in
    ''|*[!0-9]*|??????????*) bad "$name='$value' must be a whole number from $lo to $hi (digits only)" ;;
  esac
  value=$((10#$value))
  [ "$value" -ge "$lo" ] && [ "$value" -le "$hi" ] || bad "$name=$value must be from $lo to $hi"
  echo "$value"
}

case "$dir" in /*) ;; *) dir=$PWD/$dir ;; esac
case "$dir" in
  *[!A-Za-z0-9/._+@-]*)
    bad "DIR '$dir' may hold only letters, digits and / . _ + @ - (it is written into slurm.conf)" ;;
esac
marker=$dir/$marker_name

# ---- process identity: a pid is ours only while its name and start time are the recorded ones.
proc_name() { cat "/proc/$1/comm" 2>/dev/null || true; }
proc_start() {  # field 22 of /proc/PID/stat (after the parenthesised name, which may hold
  # blanks); nothing for a process that has exited (a zombie that no parent reaped yet: in a
  # container, PID 1 may never reap the daemons)
  local stat rest
  stat=$(cat "/proc/$1/stat" 2>/dev/null) || return 0
  rest=${stat##*) }
  local -a f
  read -r -a f <<<"$rest"
  case "${f[0]:-}" in Z|X|x) return 0 ;; esac
  echo "${f[19]:-}"
}
is_ours() {  # NAME PID START: PID is still the running daemon that start recorded
  [ -n "$3" ] && [ "$(proc_name "$2")" = "$1" ] && [ "$(proc_start "$2")" = "$3" ]
}

stop_daemon() {  # NAME PID START
  local name=$1 pid=$2 start=$3
  is_ours "$name" "$pid" "$start" || return 0
  kill "$pid" 2>/dev/null || true
  for _ in $(seq 50); do is_ours "$name" "$pid" "$start" || return 0; sleep 0.1; done
  is_ours "$name" "$pid" "$start" && kill -9 "$pid" 2>/dev/null || true
  for _ in $(seq 20); do is_ours "$name" "$pid" "$start" || return 0; sleep 0.1; done
}

# Reads the marker: its lines are "helisynth-slurm-local 1", "created_dir 0|1" and
# "daemon NAME PID START"; any other line makes it a marker this script did not write.
daemons=() made_dir=0
read_marker() {
  daemons=() made_dir=0
  local first=1 a b c d
  while IFS=' ' read -r a b c d; do
    if [ "$first" = 1 ]; then
      [ "$a $b" = "helisynth-slurm-local 1" ] && [ -z "$c" ] || return 1
      first=0
      continue
    fi
    case "$a" in
      created_dir) case "$b" in 0|1) made_dir=$b ;; *) return 1 ;; esac ;;
      daemon)
        case "$b" in munged|slurmctld|slurmd) ;; *) return 1 ;; esac
        case "$c$d" in ''|*[!0-9]*) return 1 ;; esac
        [ -n "$c" ] && [ -n "$d" ] || return 1
        daemons+=("$b $c $d") ;;
      *) return 1 ;;
    esac
  done <"$marker"
  [ "$first" = 0 ]
}

stop() {
  [ -e "$dir" ] || return 0
  [ -d "$dir" ] && [ ! -L "$dir" ] || die "$dir is not a folder: nothing stopped"
  [ -f "$marker" ] && [ ! -L "$marker" ] ||
    die "$dir has no $marker_name (not a cluster of 'slurm-local.sh start'): nothing stopped or removed"
  read_marker || die "$marker is not a marker this script wrote: nothing stopped or removed"
  # slurmd first (it may still run job steps), then the controller, then munge.
  local want entry name pid start
  for want in slurmd slurmctld munged; do
    for entry in "${daemons[@]}"; do
      read -r name pid start <<<"$entry"
      [ "$name" = "$want" ] && stop_daemon "$name" "$pid" "$start"
    done
  done
  for entry in "${daemons[@]}"; do
    read -r name pid start <<<"$entry"
    ! is_ours "$name" "$pid" "$start" || die "$name (pid $pid) did not stop; $dir left in place"
  done
  for entry in "${created[@]}"; do
    [ "$entry" = "$marker_name" ] && continue
    rm -rf -- "${dir:?}/$entry"
  done
  rm -f -- "$marker"
  if [ "$made_dir" = 1 ]; then rmdir -- "$dir" 2>/dev/null || true; fi
}

show_logs() {
  for f in "$dir"/log/*.log; do
    [ -f "$f" ] || continue
    echo "--- $f (last 20 lines)" >&2
    tail -n 20 "$f" >&2 || true
  done
}

# Waits for NAME's pid file and records the daemon it names in the marker.
record_daemon() {
  local name=$1 file=$2 pid="" start
  for _ in $(seq 100); do
    [ -s "$file" ] && pid=$(tr -d ' \n' <"$file") && [ -n "$pid" ] && break
    sleep 0.05
  done
  case "$pid" in ''|*[!0-9]*) return 1 ;; esac
  [ "$(proc_name "$pid")" = "$name" ] || return 1
  start=$(proc_start "$pid")
  [ -n "$start" ] || return 1
  echo "daemon $name $pid $start" >>"$marker"
}

start_failed() {
  show_logs
  die "$*"
}

# Until the node is up, any exit of `start` (an error, set -e, a signal) stops what it started.
start_ok=0
start_cleanup() {
  [ "$start_ok" = 1 ] && return 0
  say "start failed: stopping what it started in $dir"
  (stop) || true
}

start() {
  [ "$(id -u)" -eq 0 ] || die "must run as root (munged, slurmctld and slurmd run as root here)"
  local ctld_port slurmd_port up_timeout
  up_timeout=$(env_number HELISYNTH_SLURM_TIMEOUT 60 1 3600)
  ctld_port=$(env_number HELISYNTH_SLURMCTLD_PORT 0 0 65535)
  slurmd_port=$(env_number HELISYNTH_SLURMD_PORT 0 0 65535)
  for exe in munged mungekey slurmctld slurmd sinfo sbatch; do
    command -v "$exe" >/dev/null || [ -x "/usr/sbin/$exe" ] ||
      die "$exe not found: install the Debian packages slurm-wlm and munge (scripts/setup.sh)"
  done
  export PATH="$PATH:/usr/sbin:/sbin"
  local made=0
  if [ -L "$dir" ] || { [ -e "$dir" ] && [ ! -d "$dir" ]; }; then
    die "$dir exists and is not a folder: choose a new or empty folder"
  elif [ -f "$marker" ]; then
    stop  # a stale cluster of an earlier start in the same folder (a run that was killed)
  fi
  if [ -d "$dir" ] && [ -n "$(ls -A -- "$dir")" ]; then
    die "$dir is not empty and holds no cluster of 'slurm-local.sh start': choose a new or empty folder"
  fi
  if [ ! -d "$dir" ]; then
    mkdir -m 700 -- "$dir" || die "cannot create $dir"
    made=1
  fi
  printf 'helisynth-slurm-local 1\ncreated_dir %s\n' "$made" >"$marker"
  trap start_cleanup EXIT
  trap 'exit 1' INT TERM HUP
  mkdir -p "$dir"/{log,state,spool,munge}
  chmod 700 "$dir/munge"
  local host cpus conf
  host=$(hostname -s)
  # Two free TCP ports (the kernel's choice), so that the cluster does not collide with a
  # real Slurm or another test cluster; fixed ones if python3 is missing.
  if [ "$ctld_port" -eq 0 ] || [ "$slurmd_port" -eq 0 ]; then
    read -r ctld_port slurmd_port < <(python3 -c 'import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])' 2>/dev/null || echo "16817 16818")
  fi
  cpus=$(nproc)
  conf="$dir/slurm.conf"

  mungekey --create --keyfile="$dir/munge/munge.key" --force >/dev/null 2>&1 ||
    dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  chmod 400 "$dir/munge/munge.key"
  # --force: munged refuses a key folder it considers insecure (e.g. /tmp's sticky parent).
  munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
    --pid-file="$dir/munged.pid" --log-file="$dir/log/munged.log" --seed-file="$dir/munge/munge.seed" \
    || start_failed "munged did not start"
  record_daemon munged "$dir/munged.pid" || start_failed "munged did not write its pid file"

  cat >"$conf" <<EOF
# Generated by scripts/slurm-local.sh: a one-node test cluster.
ClusterName=helisynth-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups: they are not available in every container or CI machine.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/builtin
SchedulerParameters=batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=5
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$conf"
  # -c: clean start (no saved state).
  slurmctld -c -f "$conf" || start_failed "slurmctld did not start"
  record_daemon slurmctld "$dir/slurmctld.pid" || start_failed "slurmctld did not write its pid file"
  slurmd -f "$conf" -N "$host" || start_failed "slurmd did not start"
  record_daemon slurmd "$dir/slurmd.pid" || start_failed "slurmd did not write its pid file"

  local waited=0 state=""
  while :; do
    state=$(sinfo -h -N -n "$host" -o %T 2>/dev/null | head -n 1 || true)
    [ "$state" = idle ] && break
    [ "$waited" -lt $((up_timeout * 4)) ] || break
    sleep 0.25
    waited=$((waited + 1))
  done
  [ "$state" = idle ] ||
    start_failed "the node did not become idle in ${up_timeout} s (state: '${state:-no answer}')"
  start_ok=1
  echo "SLURM_CONF=$conf"
}

case "$cmd" in
  start) start ;;
  stop) stop ;;
  *) echo "usage: $0 start|stop [DIR]" >&2; exit 2 ;;
esac
