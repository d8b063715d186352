# The Stinger's firmware for the Arduino Mega 2560 (ATmega2560, 16 MHz).
#   make            build/stinger.elf and build/stinger.hex, and print avr-size
#   make test       the protocol and safety logic compiled for the host, with its unit tests
#   make flash PORT=/dev/ttyACM0   flash a real board through its bootloader (avrdude)
MCU = atmega2560
F_CPU = 16000000UL
CC = avr-gcc
OBJCOPY = avr-objcopy
SIZE = avr-size
HOSTCC ?= gcc
PORT ?= /dev/ttyACM0
BUILD = build

CFLAGS = -mmcu=$(MCU) -DF_CPU=$(F_CPU) -Os -std=gnu11 -Wall -Wextra -Werror \
         -ffunction-sections -fdata-sections -Isrc
LDFLAGS = -mmcu=$(MCU) -Wl,--gc-sections
SRC = src/main.c src/fw.c src/wire.c src/hal_avr.c
PURE = src/fw.c src/wire.c

all: $(BUILD)/stinger.hex size

$(BUILD)/stinger.elf: $(SRC) $(wildcard src/*.h) Makefile
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS) $(LDFLAGS) -o $@ $(SRC)

# The HIL's watchdog test build: the same firmware with a hook that hangs the main loop on a
# pin (STINGER_HANG_HOOK, docs/firmware.md). Never flashed; `make` does not build it.
$(BUILD)/stinger-hang.elf: $(SRC) $(wildcard src/*.h) Makefile
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -DSTINGER_HANG_HOOK $(LDFLAGS) -o $@ $(SRC)

$(BUILD)/stinger.hex: $(BUILD)/stinger.elf
	$(OBJCOPY) -O ihex -R .eeprom $< $@

size: $(BUILD)/stinger.elf
	$(SIZE) --format=avr --mcu=$(MCU) $< 2>/dev/null || $(SIZE) $<

$(BUILD)/test_fw: test/test_fw.c $(PURE) $(wildcard src/*.h) Makefile
	@mkdir -p $(BUILD)
	$(HOSTCC) -std=c11 -Wall -Wextra -Werror -g -fsanitize=address,undefined -Isrc -o $@ test/test_fw.c $(PURE)

test: $(BUILD)/test_fw
	$(BUILD)/test_fw

flash: $(BUILD)/stinger.hex
	avrdude -p m2560 -c wiring -P $(PORT) -b 115200 -D -U flash:w:$<:i

clean:
	rm -rf $(BUILD)

.PHONY: all size test flash clean
