// Every participant-facing string, in one place for translation. The survey's own texts
// (welcome, consent, instructions, completion) come from its manifest and take precedence.

export const texts = {
  appTitle: "Motion ranking study",
  loading: "Loading…",
  loadFailed: (detail: string) => `The study could not be loaded: ${detail}`,
  retry: "Try again",

  welcomeHeading: "Welcome",
  welcomeDefault: "In this study you will watch short animations of six characters and rank them.",
  consentHeading: "Consent",
  consentDefault: "Your answers are stored anonymously and used for research only.",
  consentAgree: "I have read the information above and agree to take part.",
  start: "Start",
  starting: "Starting…",
  decline: "I do not want to take part",
  declined: "Thank you for your time. You have chosen not to take part; you can close this page.",
  surveyClosed: (status: string) =>
    status === "paused"
      ? "This study is paused and takes no new participants just now. Please try again later; you can close this page."
      : status === "full"
        ? "This study has all the participants it needs, so it takes no new ones. Thank you for your interest; you can close this page."
        : "This study has closed and takes no new participants. Thank you for your interest; you can close this page.",
  checking: "Checking that your browser can show the animations…",
  screenedOut: {
    no_webgl:
      "Sorry, this study cannot run in your browser: it needs 3D graphics (WebGL), which your browser has switched " +
      "off or does not support. Please try another browser or computer. You can close this page.",
    small_screen:
      "Sorry, your screen or window is too small for this study: the characters would be too small to judge. " +
      "Please use a computer with a larger screen (or make this window bigger and reload the page).",
    low_fps: (fps: number) =>
      `Sorry, your computer cannot play the animations smoothly enough for this study (${fps.toFixed(0)} frames a ` +
      "second). Judging how smooth a movement looks needs smooth playback. Please close other programs or try " +
      "another computer. You can close this page.",
  },

  instructionsHeading: "Instructions",
  instructionsDefault:
    "Each page shows six characters, labelled A to F, performing the same motion. Watch the animation, then " +
    "order the labels from best to worst for the question at the top of the page. Drag a label into the " +
    "ranking, or focus it with Tab and press Enter. In the ranking, pick up a label with Space, move it with " +
    "the arrow keys and drop it with Space. Next becomes available once all six are ranked and the animation " +
    "has played through once.",
  trainingHeading: "Practice set",
  trainingNote: "This practice set is not recorded.",
  startTraining: "Try a practice set",
  beginSurvey: "Begin the study",

  progress: (n: number, total: number) => `Set ${n} of ${total}`,
  sectionIntro: (title: string) => `New section: ${title}`,
  sectionIntroBody: "From now on, rank the characters by a different question:",
  sectionIntroContinue: "Continue to the next section",
  loadingSet: (percent: number) => `Loading the characters… ${percent} %`,
  loadSetFailed: "The characters could not be loaded.",

  viewerLabel: "Six animated characters, labelled A to F from left to right",
  play: "Play",
  pause: "Pause",
  restart: "Restart",
  halfSpeed: "Half speed",
  resetCamera: "Reset view",
  cameraHint: "Drag to orbit, scroll to zoom.",
  loopsWatched: (n: number) => (n === 1 ? "Watched once" : `Watched ${n} times`),
  watchOnce: "Watch the animation through once to continue.",

  rankingHeading: "Your ranking",
  rankingBest: "best",
  rankingWorst: "worst",
  unrankedHeading: "Not ranked yet",
  unrankedEmpty: "All characters are ranked.",
  rankedEmpty: "Drag labels here, or focus a label below and press Enter.",
  placeLabel: (label: string, rank: number) => `Character ${label}: place at rank ${rank}`,
  rankedItem: (label: string, rank: number, total: number) =>
    `Character ${label}, rank ${rank} of ${total}. Press Space to move it.`,
  unrank: (label: string) => `Remove ${label} from the ranking`,
  rankAllSix: (n: number) => `Rank all ${n} characters to continue.`,
  next: "Next",
  dnd: {
    instructions:
      "To pick up a label, press Space or Enter. Use the arrow keys to move it up or down the ranking. " +
      "Press Space or Enter again to drop it, or Escape to cancel.",
    picked: (label: string) => `Picked up character ${label}.`,
    moving: "moving: arrows, then Space",
    over: (label: string, rank: number) => `Character ${label} is over rank ${rank}.`,
    dropped: (label: string, rank: number) => `Character ${label} dropped at rank ${rank}.`,
    droppedOutside: (label: string) => `Character ${label} was dropped.`,
    cancelled: (label: string) => `Moving character ${label} was cancelled.`,
  },

  feedbackHeading: "A few last questions",
  feedbackOptional: "(optional)",
  submit: "Submit",

  finishing: "Sending your answers…",
  offline: "You are offline. Your answers are kept on this device and will be sent when the connection returns.",
  pendingAnswers: (n: number) => (n === 1 ? "1 answer waiting to be sent." : `${n} answers waiting to be sent.`),
  rejectedAnswer: (message: string) => `The server refused an answer: ${message}`,
  completionHeading: "Study complete",
  completionDefault: "You have completed the study.",
  completionCode: "Your completion code",
  completionRedirect: "Return to Prolific",
  otherTab: "This study is open in another tab too; this tab follows its progress.",
};

export type Texts = typeof texts;
