//! The module id of a joint image: a word in the last flash page, written once per board (so one
//! image serves every module), else the build's `SNAKE_NODE_ID` (`.cargo/config.toml`).

use embassy_stm32::Peri;
use embassy_stm32::flash::Flash;
use embassy_stm32::peripherals::FLASH;
use snake_protocol::ModuleId;

/// Offset of the id word from the start of flash: the last 4 KiB page of the 512 KiB single bank
/// (address 0x0807_F000), far above any image.
pub const WORD_OFFSET: u32 = 512 * 1024 - 4096;
/// Upper half of a valid id word ("SN").
const MAGIC: u16 = 0x534E;

/// The id the build names; a build with `SNAKE_NODE_ID` outside 1..=63 does not compile.
pub const BUILD_ID: ModuleId = match ModuleId::new(decimal(env!("SNAKE_NODE_ID"))) {
    Some(id) => id,
    None => panic!("SNAKE_NODE_ID must be a module id, 1..=63"),
};

/// The id in `word` (little-endian `[id, !id, 0x4E, 0x53]`, so id 3 is 0x534E_FC03): erased flash
/// (all ones), a torn write or a stray value fails the magic or the complement check.
pub fn parse(word: u32) -> Option<ModuleId> {
    let [id, check, lo, hi] = word.to_le_bytes();
    if u16::from_le_bytes([lo, hi]) != MAGIC || check != !id {
        return None;
    }
    ModuleId::new(id)
}

/// The id word's module if the word is valid, else [`BUILD_ID`].
pub fn read(flash: Peri<'static, FLASH>) -> ModuleId {
    let mut word = [0xFF; 4];
    let read = Flash::new_blocking(flash).blocking_read(WORD_OFFSET, &mut word);
    read.ok().and_then(|()| parse(u32::from_le_bytes(word))).unwrap_or(BUILD_ID)
}

/// A decimal number of at most three digits; anything else gives 0, which no module has.
const fn decimal(s: &str) -> u8 {
    let mut rest = s.as_bytes();
    if rest.is_empty() || rest.len() > 3 {
        return 0;
    }
    let mut value: u16 = 0;
    while let [digit, tail @ ..] = rest {
        if !digit.is_ascii_digit() {
            return 0;
        }
        value = value * 10 + (*digit - b'0') as u16;
        rest = tail;
    }
    if value > 255 { 0 } else { value as u8 }
}
