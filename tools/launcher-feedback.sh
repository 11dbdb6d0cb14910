# Feedback for `./start --from-launcher` (the desktop entry's command, which runs without a terminal).
#
# usage: . tools/launcher-feedback.sh; armlab_start_from_launcher [ARMLAB ARGUMENTS]
# All output of the set-up and of the station goes to the log file armlab_log_file names; a desktop notice
# (notify-send, zenity or kdialog, the first on PATH; none: the log only) says when a first set-up is under way
# and, when the start fails, what went wrong and where the log is.

armlab_log_file() {
  printf '%s/ArmLab Station/start.log\n' "${XDG_CACHE_HOME:-$HOME/.cache}"
}

armlab_notifier() {
  # Prints the first desktop notifier on PATH, or nothing.
  local tool
  for tool in notify-send zenity kdialog; do
    command -v "$tool" >/dev/null 2>&1 && { printf '%s\n' "$tool"; return 0; }
  done
  return 0
}

armlab_notify() {
  # usage: armlab_notify info|error TEXT — shows TEXT on the desktop; info notices do not wait.
  local kind="$1" text="$2" tool
  tool="$(armlab_notifier)"
  case "$tool:$kind" in
    notify-send:info) notify-send -a "ArmLab Station" "ArmLab Station" "$text" & ;;
    notify-send:error) notify-send -a "ArmLab Station" -u critical "ArmLab Station could not start" "$text" ;;
    zenity:info) zenity --notification --text="ArmLab Station: $text" & ;;
    zenity:error) zenity --error --title="ArmLab Station could not start" --text="$text" ;;
    kdialog:info) kdialog --title "ArmLab Station" --passivepopup "$text" 15 & ;;
    kdialog:error) kdialog --title "ArmLab Station could not start" --error "$text" ;;
  esac
}

armlab_start_failed() {
  # Tells the desktop the start failed, with the log's last line and its path, and exits 1.
  local log last
  log="$(armlab_log_file)"
  wait  # for an info notice still showing, so the notices come in order
  last="$(tail -n 1 "$log" 2>/dev/null)"
  armlab_notify error "${last:+$last
}The full output is in $log"
  exit 1
}

armlab_start_from_launcher() {
  # Sets up the environment (first run) and runs .venv/bin/armlab "$@", all output into the log; never returns.
  local log status
  log="$(armlab_log_file)"
  mkdir -p "$(dirname "$log")" || exit 1
  exec >"$log" 2>&1
  printf 'ArmLab Station started from the launcher, %s\n' "$(date)"
  . tools/setup-env.sh runtime || armlab_start_failed
  .venv/bin/armlab "$@"
  status=$?
  [ "$status" = 0 ] || armlab_start_failed
  exit 0
}
