# Builds the firmware (Debian's arduino-builder) and the simavr harness into firmware/build/.
#   make -C firmware/sim            both
#   make -C firmware/sim run        start the harness on the firmware (prints "PTY /dev/pts/N")
# Needs: gcc-avr avr-libc binutils-avr arduino-core-avr arduino-builder simavr libsimavr-dev
#        libsimavrparts1 (apt).

BUILD := ../build
SKETCH := ../rrr_servo/rrr_servo.ino
ELF := $(BUILD)/sketch/rrr_servo.ino.elf
HARNESS := $(BUILD)/rrr_sim

# DECIMAL_DIG: Debian's arduino-core-avr 1.8 expects a newer gcc-avr than 5.4.
ARDUINO_BUILDER_FLAGS := -compile -hardware /usr/share/arduino/hardware \
	-hardware /usr/share/arduino-builder -tools /usr/share/arduino-builder \
	-fqbn arduino:avr:uno -core-api-version 10819 \
	-prefs=compiler.cpp.extra_flags=-DDECIMAL_DIG=__DECIMAL_DIG__

CFLAGS := -O2 -Wall -Wextra -std=gnu11 -I/usr/include/simavr
LDLIBS := -lsimavrparts -lsimavr -lutil -lpthread

all: $(ELF) $(HARNESS)

$(ELF): $(wildcard ../rrr_servo/*)
	mkdir -p $(BUILD)/sketch
	arduino-builder $(ARDUINO_BUILDER_FLAGS) -build-path $(abspath $(BUILD)/sketch) $(SKETCH)

$(HARNESS): rrr_sim.c
	mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -o $@ $< $(LDLIBS)

run: all
	$(HARNESS) $(ELF)

clean:
	rm -rf $(BUILD)

.PHONY: all run clean
