#!/bin/sh
# Entry point of the handover image: `handover "$@"`, never as root.
#
# Services run as the image's non-root user. A container started as root (the
# compose file does so for the recorder only, so that it can write to a bind-mounted
# folder whatever that folder's owner) first adopts the owner of $HANDOVER_DATA_DIR:
# files it writes there then belong to whoever owns the folder on the host. A
# root-owned folder (the one Docker creates when ./runs did not exist) is handed to
# the image's user first.
set -e
if [ "$(id -u)" = 0 ]; then
  dir="${HANDOVER_DATA_DIR:-/app/runs}"
  mkdir -p "$dir"
  uid=$(stat -c %u "$dir")
  gid=$(stat -c %g "$dir")
  if [ "$uid" = 0 ]; then
    uid=$(id -u handover)
    gid=$(id -g handover)
    chown "$uid:$gid" "$dir"
  fi
  exec setpriv --reuid="$uid" --regid="$gid" --clear-groups env HOME=/tmp handover "$@"
fi
exec handover "$@"
