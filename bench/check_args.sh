# Argument checks shared by the bench/ scripts (sourced by compare_lammps.sh and scaling.sh, which
# must refuse a bad argument before they install or run anything): each prints a message naming
# the argument and exits with code 2.
need_whole() {  # NAME VALUE [MAX]: a whole number from 1 (to MAX)
  if [[ "$2" =~ ^[1-9][0-9]*$ ]] && { [ -z "${3:-}" ] || [ "$2" -le "$3" ]; }; then return 0; fi
  if [ -n "${3:-}" ]; then echo "$1 must be a whole number from 1 to $3, not $2" >&2
  else echo "$1 must be a positive whole number, not $2" >&2; fi
  exit 2
}
need_size_cm() {  # VALUE: the side of weft bench's patch, the range of its --size-cm
  if [[ "$1" =~ ^[0-9]+([.][0-9]+)?$ ]] && python3 -c "import sys; sys.exit(not 1 <= float('$1') <= 30)"; then return 0; fi
  echo "SIZE_CM must be a number from 1 to 30 (cm), not $1" >&2
  exit 2
}
