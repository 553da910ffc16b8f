// The status lines above every stage: another tab, offline, answers waiting, an answer refused.
import { texts } from "../../texts";

export interface BannerState {
  otherTab: boolean;
  online: boolean;
  pending: number;
  rejected: string | null;
  finishing: boolean;
}

export function Banner({ otherTab, online, pending, rejected, finishing }: BannerState) {
  return (
    <>
      {otherTab ? (
        <p className="banner subtle" role="status" data-testid="other-tab">
          {texts.otherTab}
        </p>
      ) : null}
      {!online ? (
        <p className="banner" role="status">
          {texts.offline}
        </p>
      ) : null}
      {pending > 0 && !finishing ? (
        <p className="banner subtle" role="status" data-testid="pending">
          {texts.pendingAnswers(pending)}
        </p>
      ) : null}
      {rejected ? (
        <p className="banner error" role="alert">
          {texts.rejectedAnswer(rejected)}
        </p>
      ) : null}
    </>
  );
}
