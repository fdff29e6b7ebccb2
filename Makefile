# rcsim - build, tests, benchmarks and runs.
#
#   make          build build/rcsim
#   make run      the main job (see README)
#   make test     every test, plain and under ASan+UBSan (build/asan/), the threaded
#                 ones under TSan too (build/tsan/)
#   make bench    benchmark figures as "bench: NAME VALUE UNIT" lines
#
# Every target first installs the Debian packages it needs (as root), or
# prints the exact apt-get line and stops with exit code 2.

CC      ?= gcc
BUILD   ?= build
SAN     ?=
CFLAGS  ?= -O2 -g
WARN    := -Wall -Wextra -Wshadow -Wstrict-prototypes -Werror
# -ffp-contract=off: no fused multiply-add, so results are the same bit for
# bit on hosts whose compilers would otherwise fuse (aarch64, -march=native).
CPPFLAGS := -std=c11 -ffp-contract=off -D_DEFAULT_SOURCE -Isrc -Isim -Imodel -MMD -MP \
            -DRCSIM_VERSION='"$(VERSION)"'
LDLIBS  := -lembree3 -linih -lpng -lsqlite3 -lpthread -lm
VERSION := $(shell git describe --always --dirty 2>/dev/null || echo unknown)

ifeq ($(SAN),asan)
  CFLAGS  := -O1 -g -fno-omit-frame-pointer
  SANFLAGS := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
endif
ifeq ($(SAN),tsan)
  CFLAGS  := -O1 -g -fno-omit-frame-pointer
  SANFLAGS := -fsanitize=thread
endif

PACKAGES := gcc make libembree-dev libsqlite3-dev sqlite3 gnuplot-nox libpng-dev \
            libinih-dev libcmocka-dev povray-examples

SRC      := $(wildcard src/*.c sim/*.c model/*.c)
APP_OBJ  := $(patsubst %.c,$(BUILD)/obj/%.o,$(SRC))
LIB_OBJ  := $(filter-out $(BUILD)/obj/src/main.o,$(APP_OBJ))
TESTS    := $(patsubst tests/%.c,$(BUILD)/tests/%,$(wildcard tests/test_*.c))
BENCHES  := $(patsubst tests/bench/%.c,$(BUILD)/bench/%,$(wildcard tests/bench/*.c))

.PHONY: all deps run plots paper images test test-plain test-asan test-tsan bench clean
all: $(BUILD)/rcsim

deps:
	@missing=""; for p in $(PACKAGES); do \
	  dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' \
	    || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing:$$missing"; \
	    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $$missing \
	      || { echo "apt-get install failed for:$$missing"; exit 2; }; \
	  else \
	    echo "rcsim needs these Debian packages. Run:"; \
	    echo "  sudo apt-get install -y$$missing"; exit 2; \
	  fi; \
	fi

$(BUILD)/rcsim: $(APP_OBJ) | deps
	$(CC) $(SANFLAGS) -o $@ $^ $(LDLIBS)

$(BUILD)/obj/%.o: %.c | deps
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARN) $(SANFLAGS) -c -o $@ $<

$(BUILD)/tests/%: tests/%.c $(LIB_OBJ) | deps
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARN) $(SANFLAGS) -o $@ $< $(LIB_OBJ) $(LDLIBS) -lcmocka

$(BUILD)/bench/%: tests/bench/%.c $(LIB_OBJ) | deps
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(WARN) -o $@ $< $(LIB_OBJ) $(LDLIBS)

# The tests run from the repository root and find the binary under test in
# RCSIM (the CLI tests run it as a user would).
test-plain: $(BUILD)/rcsim $(TESTS)
	@status=0; for t in $(TESTS); do \
	  echo "== $$t"; RCSIM=$(BUILD)/rcsim $$t || status=1; done; exit $$status

test-asan: deps
	@$(MAKE) --no-print-directory BUILD=build/asan SAN=asan test-plain

# ThreadSanitizer over the threaded parts: the engine, native runs of all
# methods (render cache, display) and simulated runs. No suppressions.
TSAN_TESTS := test_engine test_methods test_simulated test_rcache
test-tsan: deps
	@$(MAKE) --no-print-directory BUILD=build/tsan SAN=tsan build/tsan/rcsim \
	  $(addprefix build/tsan/tests/,$(TSAN_TESTS))
	@status=0; for t in $(TSAN_TESTS); do echo "== build/tsan/tests/$$t"; \
	  RCSIM=build/tsan/rcsim RCSIM_TSAN_PASS=1 \
	  TSAN_OPTIONS=halt_on_error=1:exitcode=66:suppressions=tests/tsan.supp \
	  build/tsan/tests/$$t || status=1; done; exit $$status

# Both builds always run; the target fails if either had a failure.
test: deps
	@status=0; \
	$(MAKE) --no-print-directory test-plain || status=1; \
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  $(MAKE) --no-print-directory test-asan || status=1; \
	$(MAKE) --no-print-directory test-tsan || status=1; \
	if [ $$status = 0 ]; then echo "make test: all test programs passed (plain, ASan+UBSan, TSan)"; \
	else echo "make test: FAILURES (see above)"; fi; exit $$status

bench: $(BUILD)/rcsim $(BENCHES)
	@mkdir -p results
	@for b in $(BENCHES); do $$b; done | tee results/bench.txt

DB ?= results/results.db

# The main job: the quickstart sweep on the simulated Origin 3800 into the
# results database, its table, and its figures in plots/out/.
run: $(BUILD)/rcsim
	$(BUILD)/rcsim sweep configs/experiments/quickstart.ini --db $(DB)
	$(BUILD)/rcsim report --db $(DB) --where "experiment = 'quickstart'"
	@$(MAKE) --no-print-directory plots DB=$(DB)

# The figures from an existing database (DB=FILE to pick another).
plots: deps
	@sh plots/draw.sh $(DB) plots/out

# The seed's experiments and the prediction past 31 processors; SCALE=0.25
# shrinks every image (and tile) for a quick look.
PAPER := fig4 fig5 fig6 fig7 fig8 scale64 sched
SCALE ?= 1
paper: $(BUILD)/rcsim
	@for e in $(PAPER); do \
	  $(BUILD)/rcsim sweep configs/experiments/$$e.ini --db $(DB) --set scale=$(SCALE) || exit 1; \
	done
	@$(MAKE) --no-print-directory plots DB=$(DB)

# Reference images of both scenes, fully ray traced.
images: $(BUILD)/rcsim
	@mkdir -p results
	$(BUILD)/rcsim render --scene configs/scenes/teapot.ini --width 512 --height 512 \
	  --out results/teapot.png
	$(BUILD)/rcsim render --scene configs/scenes/room.ini --width 512 --height 512 \
	  --out results/room.png

clean:
	rm -rf build results/bench.txt

-include $(APP_OBJ:.o=.d)
